#include "parallel_sfm/global_refinement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include "optim/bundle_adjustment.h"
#include "parallel_sfm/refinement_steps.h"
#include "sfm/incremental_mapper.h"
#include "util/logging.h"
#include "util/timer.h"

namespace colmap_ext {
namespace parallel_sfm {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

namespace {

// Camera centres of the registered images.
std::unordered_map<colmap::image_t, Eigen::Vector3d> CameraCentres(
    const colmap::Reconstruction& reconstruction) {
  std::unordered_map<colmap::image_t, Eigen::Vector3d> centres;
  for (const colmap::image_t image_id : reconstruction.RegImageIds()) {
    centres[image_id] = reconstruction.Image(image_id).ProjectionCenter();
  }
  return centres;
}

// How far the refinement moved the cameras it kept: RMS and largest shift
// of their centres from `before`.
void RecordCameraShift(
    const std::unordered_map<colmap::image_t, Eigen::Vector3d>& before,
    const colmap::Reconstruction& reconstruction, RefinementSummary* summary) {
  double sum_squares = 0;
  size_t count = 0;
  for (const auto& [image_id, centre] : CameraCentres(reconstruction)) {
    const auto was = before.find(image_id);
    if (was == before.end()) continue;
    const double shift = (centre - was->second).norm();
    sum_squares += shift * shift;
    summary->camera_shift_max = std::max(summary->camera_shift_max, shift);
    ++count;
  }
  summary->camera_shift_rms = count > 0 ? std::sqrt(sum_squares / count) : 0;
}

// Records the step and reports it; the refinement may stop here.
void AddStep(const std::string& name,
             const colmap::Reconstruction& reconstruction,
             const colmap::Timer& timer, const RefinementMonitor& monitor,
             RefinementSummary* summary) {
  RefinementStep step;
  step.name = name;
  step.seconds = timer.ElapsedSeconds();
  step.num_points = reconstruction.NumPoints3D();
  step.num_observations = reconstruction.ComputeNumObservations();
  step.mean_track_length = reconstruction.ComputeMeanTrackLength();
  step.reproj_error = reconstruction.ComputeMeanReprojectionError();
  summary->steps.push_back(step);
  if (monitor.on_step) monitor.on_step(step);
  ThrowIfStopped(monitor.stop);
}

// The bundle adjustment of all cameras on tie points selected now,
// recorded in `summary`.
void AdjustAndStep(const GlobalRefinementOptions& options,
                   const TiePointOptions& tie_options,
                   const colmap::IncrementalMapperOptions& mapper_options,
                   const colmap::Timer& timer, const RefinementMonitor& monitor,
                   const ModelPriors* priors,
                   colmap::Reconstruction* reconstruction,
                   RefinementSummary* summary) {
  UpdatePointErrors(reconstruction);
  const auto tie_points = SelectTiePoints(*reconstruction, tie_options);
  summary->num_tie_points = tie_points.size();
  summary->tie_adjustment = AdjustOnTiePoints(
      RefinementBundleOptions(options, mapper_options, priors), tie_points,
      reconstruction, monitor, GaugeOf(priors));
  ++summary->tie_rounds;
  UpdatePointErrors(reconstruction);
  AddStep("cameras adjusted on " + std::to_string(tie_points.size()) +
              " tie points (the other points not yet moved)",
          *reconstruction, timer, monitor, summary);
}

// COLMAP's global refinement as its mapper ends a reconstruction
// (IterativeGlobalRefinement, controllers/incremental_mapper.cc): all
// cameras and points adjusted together with the global BA's gauge, tracks
// completed and merged, points filtered, repeated until at most
// ba_global_max_refinement_change of the observations change.
void RefineAllPoints(const GlobalRefinementOptions& options,
                     const colmap::IncrementalMapperOptions& mapper_options,
                     const RefinementMonitor& monitor,
                     const ModelPriors* priors,
                     colmap::IncrementalMapper* mapper,
                     colmap::Reconstruction* reconstruction,
                     RefinementSummary* summary) {
  const std::vector<colmap::image_t>& reg = reconstruction->RegImageIds();
  if (reg.size() < 2 || reconstruction->NumPoints3D() == 0) return;
  const auto tri_options = mapper_options.Triangulation();
  TieAdjustmentResult& result = summary->all_points_adjustment;
  const colmap::BundleAdjustmentOptions ba_options =
      RefinementBundleOptions(options, mapper_options, priors);
  RepeatWhileChanging(
      mapper_options, *reconstruction, [&]() -> std::optional<size_t> {
        ++summary->all_points_rounds;
        ceres::Solver::Summary ceres_summary;
        if (!SolveWatched(monitor, "cameras and all points", ba_options,
                          GlobalBundleAdjustmentConfig(reg, GaugeOf(priors)),
                          reconstruction,
                          &ceres_summary)) {
          result.outcome = TieAdjustment::kFailed;
          return std::nullopt;
        }
        result.iterations += static_cast<int>(ceres_summary.iterations.size());
        result.outcome = Converged(ceres_summary) ? TieAdjustment::kConverged
                                                  : TieAdjustment::kNotConverged;
        return mapper->CompleteTracks(tri_options) +
               mapper->MergeTracks(tri_options) +
               FilterPoints(mapper_options, reconstruction, summary);
      });
}

}  // namespace

BundleGauge GaugeOf(const ModelPriors* priors) {
  if (priors == nullptr || priors->priors.Empty()) return BundleGauge::kColmap;
  return priors->collinear ? BundleGauge::kPriorsOnALine : BundleGauge::kPriors;
}

colmap::BundleAdjustmentConfig GlobalBundleAdjustmentConfig(
    const std::vector<colmap::image_t>& reg_image_ids, const BundleGauge gauge) {
  colmap::BundleAdjustmentConfig config;
  for (const colmap::image_t image_id : reg_image_ids) {
    config.AddImage(image_id);
  }
  if (gauge != BundleGauge::kPriors) config.SetConstantPose(reg_image_ids[0]);
  if (gauge == BundleGauge::kColmap) config.SetConstantTvec(reg_image_ids[1], {0});
  return config;
}

bool GlobalRefinementOptions::TakesColmapRefinement(
    const size_t num_reg_images) const {
  return colmap_refinement_max_images > 0 &&
         num_reg_images <= static_cast<size_t>(colmap_refinement_max_images);
}

GlobalRefinementOptions GlobalRefinementOptions::ForModel(
    const size_t num_reg_images) const {
  GlobalRefinementOptions options = *this;
  if (TakesColmapRefinement(num_reg_images)) {
    options.all_points = true;
    options.cauchy_scale = 0;
    options.function_tolerance = 0;
  }
  return options;
}

bool GlobalRefinementOptions::Check() const {
  CHECK_OPTION_GE(cauchy_scale, 0.0);
  CHECK_OPTION_GE(function_tolerance, 0.0);
  CHECK_OPTION_GE(max_images_direct_solver, 0);
  CHECK_OPTION_GE(colmap_refinement_max_images, 0);
  return tie_points.Check();
}

const char* TieAdjustmentText(const TieAdjustment outcome) {
  switch (outcome) {
    case TieAdjustment::kConverged:
      return "converged";
    case TieAdjustment::kNotConverged:
      return "stopped at the iteration limit without converging";
    case TieAdjustment::kFailed:
      return "failed; the cameras are those before it";
    case TieAdjustment::kSkipped:
      return "skipped (fewer than 2 images or no tie point)";
  }
  return "";
}

colmap::BundleAdjustmentOptions RefinementBundleOptions(
    const GlobalRefinementOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const ModelPriors* priors) {
  colmap::BundleAdjustmentOptions ba_options =
      mapper_options.GlobalBundleAdjustment();
  if (options.cauchy_scale > 0) {
    ba_options.loss_function_type =
        colmap::BundleAdjustmentOptions::LossFunctionType::CAUCHY;
    ba_options.loss_function_scale = options.cauchy_scale;
  }
  ba_options.solver_options.function_tolerance = options.function_tolerance;
  ba_options.max_num_images_direct_sparse_solver =
      options.max_images_direct_solver;
  if (priors != nullptr) AddPriorsToBundle(&priors->priors, &ba_options);
  return ba_options;
}

TieAdjustmentResult AdjustOnTiePoints(
    const colmap::BundleAdjustmentOptions& ba_options,
    const std::unordered_set<colmap::point3D_t>& tie_points,
    colmap::Reconstruction* reconstruction, const RefinementMonitor& monitor,
    const BundleGauge gauge) {
  TieAdjustmentResult result;
  colmap::Reconstruction subset = *reconstruction;
  for (const colmap::point3D_t id : reconstruction->Point3DIds()) {
    if (tie_points.count(id) == 0) subset.DeletePoint3D(id);
  }
  const std::vector<colmap::image_t>& reg = subset.RegImageIds();
  if (reg.size() < 2 || subset.NumPoints3D() == 0) return result;
  ceres::Solver::Summary summary;
  if (!SolveWatched(monitor,
                    "cameras on " + std::to_string(subset.NumPoints3D()) +
                        " tie points",
                    ba_options, GlobalBundleAdjustmentConfig(reg, gauge), &subset,
                    &summary)) {
    return result;
  }
  result.iterations = static_cast<int>(summary.iterations.size());
  if (summary.termination_type == ceres::FAILURE) {
    result.outcome = TieAdjustment::kFailed;
    return result;
  }
  result.outcome = Converged(summary) ? TieAdjustment::kConverged
                                      : TieAdjustment::kNotConverged;
  for (const colmap::image_t image_id : reg) {
    colmap::Image& image = reconstruction->Image(image_id);
    image.SetQvec(subset.Image(image_id).Qvec());
    image.SetTvec(subset.Image(image_id).Tvec());
  }
  for (const auto& [camera_id, camera] : subset.Cameras()) {
    reconstruction->Camera(camera_id).SetParams(camera.Params());
  }
  return result;
}

namespace {

// The refinement's steps, in order, on the merged model.
void RunSchedule(const GlobalRefinementOptions& options,
                 const colmap::IncrementalMapperOptions& mapper_options,
                 const colmap::DatabaseCache& database_cache,
                 const colmap::Timer& timer, const RefinementMonitor& monitor,
                 const ModelPriors* priors, const ModelSource source,
                 colmap::Reconstruction* reconstruction,
                 RefinementSummary* summary) {
  colmap::IncrementalMapper mapper(&database_cache);
  if (source == ModelSource::kOneCluster && options.all_points) {
    // COLMAP's mapper made this model and nothing was merged into it: no
    // cluster borders to triangulate across, one set of intrinsics. It ends
    // as COLMAP's mapper ends (steps 1-2 only re-did what its mapper did).
    AddStep("as mapped (one cluster)", *reconstruction, timer, monitor, summary);
    mapper.BeginReconstruction(reconstruction);
    RefineAllPoints(options, mapper_options, monitor, priors, &mapper,
                    reconstruction, summary);
    mapper.FilterImages(mapper_options.Mapper());
    mapper.EndReconstruction(/*discard=*/false);
    return;
  }
  AddStep("merged", *reconstruction, timer, monitor, summary);
  mapper.BeginReconstruction(reconstruction);
  // 1. The cameras of all clusters adjusted together on tie points (the
  // points start where their clusters put them; the BA moves the tie
  // points, step 2 the others). Their
  // reprojection errors do not tell good points from bad yet: a camera that
  // several clusters share (one camera for all images, as COLMAP's reader
  // makes for one drone) keeps the intrinsics of one cluster, so the points
  // of the others reproject badly (12 px mean on a real set) until this BA
  // has adjusted it. An error limit here left the other clusters out of the
  // BA and four in ten of their points to the filter;
  // every point passed its cluster mapper's filters, and the Cauchy loss
  // copes with the rest.
  AdjustAndStep(options, options.tie_points, mapper_options, timer, monitor,
                priors, reconstruction, summary);
  // 2. Points that fit the adjusted cameras, tracks across the borders.
  ReestimateAndFilter(mapper_options, monitor, reconstruction, summary);
  AddStep("points re-estimated, filtered", *reconstruction, timer, monitor,
          summary);
  TriangulateAcrossBorders(mapper_options, &mapper);
  CompleteTracks(mapper_options, &mapper);
  ReestimateAndFilter(mapper_options, monitor, reconstruction, summary);
  AddStep("tracks completed, filtered", *reconstruction, timer, monitor,
          summary);
  if (options.all_points) {
    // 3. (Optional) COLMAP's global refinement on all points, which has the
    // tracks across the borders too.
    RefineAllPoints(options, mapper_options, monitor, priors, &mapper,
                    reconstruction, summary);
  }
  mapper.FilterImages(mapper_options.Mapper());
  mapper.EndReconstruction(/*discard=*/false);
}

}  // namespace

RefinementSummary RefineGlobally(
    const GlobalRefinementOptions& model_options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const colmap::DatabaseCache& database_cache,
    colmap::Reconstruction* reconstruction, const RefinementMonitor& monitor,
    const ModelPriors* priors, const ModelSource source) {
  colmap::Timer timer;
  timer.Start();
  RefinementSummary summary;
  const size_t num_reg_images = reconstruction->NumRegImages();
  const GlobalRefinementOptions options = model_options.ForModel(num_reg_images);
  summary.colmap_refinement =
      model_options.TakesColmapRefinement(num_reg_images);
  UpdatePointErrors(reconstruction);
  summary.num_points_before = reconstruction->NumPoints3D();
  summary.reproj_error_before = reconstruction->ComputeMeanReprojectionError();
  const std::unordered_map<colmap::image_t, Eigen::Vector3d> centres_before =
      CameraCentres(*reconstruction);

  RunSchedule(options, mapper_options, database_cache, timer, monitor, priors,
              source, reconstruction, &summary);

  UpdatePointErrors(reconstruction);
  AddStep(options.all_points ? "all points adjusted, filtered (final)"
                             : "points re-estimated, filtered (final)",
          *reconstruction, timer, monitor, &summary);
  summary.num_points_after = reconstruction->NumPoints3D();
  summary.reproj_error_after = reconstruction->ComputeMeanReprojectionError();
  RecordCameraShift(centres_before, *reconstruction, &summary);
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
