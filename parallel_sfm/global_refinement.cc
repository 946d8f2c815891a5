#include "parallel_sfm/global_refinement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include "optim/bundle_adjustment.h"
#include "sfm/incremental_mapper.h"
#include "util/logging.h"
#include "util/timer.h"

namespace colmap_ext {
namespace parallel_sfm {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

namespace {

bool Converged(const ceres::Solver::Summary& summary) {
  const auto termination = summary.termination_type;
  return termination == ceres::CONVERGENCE || termination == ceres::USER_SUCCESS;
}

// The monitor inside one bundle adjustment: a Ceres callback after each
// iteration that reports it and aborts the solve when asked to stop.
class WatchedAdjustment : public ceres::IterationCallback {
 public:
  WatchedAdjustment(const RefinementMonitor& monitor, std::string name,
                    const int max_iterations)
      : monitor_(monitor), name_(std::move(name)), max_iterations_(max_iterations) {
    timer_.Start();
  }

  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override {
    if (monitor_.stop && monitor_.stop()) {
      aborted_ = true;
      return ceres::SOLVER_ABORT;
    }
    if (monitor_.on_iteration) {
      monitor_.on_iteration(name_, summary.iteration, max_iterations_,
                            timer_.ElapsedSeconds());
    }
    return ceres::SOLVER_CONTINUE;
  }

  // True once it aborted the solve for the stop callback.
  bool Aborted() const { return aborted_; }

 private:
  const RefinementMonitor& monitor_;
  const std::string name_;
  const int max_iterations_;
  colmap::Timer timer_;
  bool aborted_ = false;
};

// COLMAP's BundleAdjuster on `config` under the monitor (`name`: what it
// adjusts): Solve()'s result, its Ceres summary in *summary. Throws Stopped
// when the monitor stopped it.
bool SolveWatched(const RefinementMonitor& monitor, const std::string& name,
                  colmap::BundleAdjustmentOptions ba_options,
                  const colmap::BundleAdjustmentConfig& config,
                  colmap::Reconstruction* reconstruction,
                  ceres::Solver::Summary* summary) {
  WatchedAdjustment watch(monitor, name,
                          ba_options.solver_options.max_num_iterations);
  ba_options.solver_options.callbacks.push_back(&watch);
  colmap::BundleAdjuster adjuster(ba_options, config);
  const bool solved = adjuster.Solve(reconstruction);
  if (watch.Aborted()) throw Stopped();
  *summary = adjuster.Summary();
  return solved;
}

// Every point re-estimated with all cameras held fixed; false when Ceres
// did not converge.
bool ReestimatePoints(const colmap::IncrementalMapperOptions& mapper_options,
                      const RefinementMonitor& monitor,
                      colmap::Reconstruction* reconstruction) {
  colmap::BundleAdjustmentConfig config;
  for (const colmap::image_t image_id : reconstruction->RegImageIds()) {
    config.AddImage(image_id);
    config.SetConstantPose(image_id);
  }
  for (const auto& [camera_id, camera] : reconstruction->Cameras()) {
    config.SetConstantCamera(camera_id);
  }
  colmap::BundleAdjustmentOptions ba_options =
      mapper_options.GlobalBundleAdjustment();
  ba_options.refine_focal_length = false;
  ba_options.refine_principal_point = false;
  ba_options.refine_extra_params = false;
  ceres::Solver::Summary summary;
  return SolveWatched(monitor, "points", ba_options, config, reconstruction,
                      &summary) &&
         Converged(summary);
}

// Recomputes every point's mean reprojection error (BA leaves the stored
// errors stale) without filtering anything.
void UpdatePointErrors(colmap::Reconstruction* reconstruction) {
  reconstruction->FilterAllPoints3D(std::numeric_limits<double>::max(), 0.0);
}

// COLMAP's mapper filter (IncrementalMapper::FilterPoints: reprojection
// error, then triangulation angle, over all points), each half counted;
// returns the filtered observations.
size_t FilterPoints(const colmap::IncrementalMapperOptions& mapper_options,
                    colmap::Reconstruction* reconstruction,
                    RefinementSummary* summary) {
  const colmap::IncrementalMapper::Options options = mapper_options.Mapper();
  const std::unordered_set<colmap::point3D_t> ids = reconstruction->Point3DIds();
  const size_t before = reconstruction->NumPoints3D();
  size_t filtered =
      reconstruction->FilterPoints3D(options.filter_max_reproj_error, 0.0, ids);
  const size_t after_error = reconstruction->NumPoints3D();
  filtered += reconstruction->FilterPoints3D(std::numeric_limits<double>::max(),
                                             options.filter_min_tri_angle, ids);
  summary->points_dropped_reprojection += before - after_error;
  summary->points_dropped_angle += after_error - reconstruction->NumPoints3D();
  return filtered;
}

// The loop of COLMAP's IterativeGlobalRefinement: `round` (which returns
// the observations it changed, or nothing to stop) up to
// ba_global_max_refinements times, until at most
// ba_global_max_refinement_change of the observations change.
template <typename Round>
void RepeatWhileChanging(const colmap::IncrementalMapperOptions& mapper_options,
                         const colmap::Reconstruction& reconstruction,
                         Round round) {
  for (int i = 0; i < mapper_options.ba_global_max_refinements; ++i) {
    const size_t num_observations = reconstruction.ComputeNumObservations();
    const std::optional<size_t> changed = round();
    if (!changed || *changed <= mapper_options.ba_global_max_refinement_change *
                                    num_observations) {
      return;
    }
  }
}

// One re-estimation of every point (cameras held), counted in `summary`.
void ReestimatePointsCounted(
    const colmap::IncrementalMapperOptions& mapper_options,
    const RefinementMonitor& monitor, colmap::Reconstruction* reconstruction,
    RefinementSummary* summary) {
  ++summary->point_passes;
  if (!ReestimatePoints(mapper_options, monitor, reconstruction)) {
    ++summary->point_passes_not_converged;
  }
}

// Re-estimates the points with the cameras held and filters them as
// COLMAP's mapper does, until few observations change.
void ReestimateAndFilter(const colmap::IncrementalMapperOptions& mapper_options,
                         const RefinementMonitor& monitor,
                         colmap::Reconstruction* reconstruction,
                         RefinementSummary* summary) {
  RepeatWhileChanging(mapper_options, *reconstruction,
                      [&]() -> std::optional<size_t> {
                        ReestimatePointsCounted(mapper_options, monitor,
                                                reconstruction, summary);
                        return FilterPoints(mapper_options, reconstruction,
                                            summary);
                      });
}

// COLMAP's track completion, merging and re-triangulation: they create the
// tracks that cross cluster borders, which the cluster models lack.
void CompleteTracks(const colmap::IncrementalMapperOptions& mapper_options,
                    colmap::IncrementalMapper* mapper) {
  const auto tri_options = mapper_options.Triangulation();
  mapper->CompleteTracks(tri_options);
  mapper->MergeTracks(tri_options);
  mapper->Retriangulate(tri_options);
}

// COLMAP's triangulation of each registered image, as its mapper does when
// it registers one: the correspondences between images of different
// clusters that no cluster model triangulated become tracks.
void TriangulateAcrossBorders(
    const colmap::IncrementalMapperOptions& mapper_options,
    colmap::IncrementalMapper* mapper) {
  const auto tri_options = mapper_options.Triangulation();
  for (const colmap::image_t image_id :
       mapper->GetReconstruction().RegImageIds()) {
    mapper->TriangulateImage(tri_options, image_id);
  }
}

// Camera centres of the registered images.
std::unordered_map<colmap::image_t, Eigen::Vector3d> CameraCentres(
    const colmap::Reconstruction& reconstruction) {
  std::unordered_map<colmap::image_t, Eigen::Vector3d> centres;
  for (const colmap::image_t image_id : reconstruction.RegImageIds()) {
    centres[image_id] = reconstruction.Image(image_id).ProjectionCenter();
  }
  return centres;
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

// One bundle adjustment of all cameras on freshly selected tie points,
// counted in `summary` (TieAdjustment is ordered from best to worst).
void AdjustAndStep(const GlobalRefinementOptions& options,
                   const TiePointOptions& tie_options,
                   const colmap::IncrementalMapperOptions& mapper_options,
                   const colmap::Timer& timer, const RefinementMonitor& monitor,
                   colmap::Reconstruction* reconstruction,
                   RefinementSummary* summary) {
  UpdatePointErrors(reconstruction);
  const auto tie_points = SelectTiePoints(*reconstruction, tie_options);
  summary->num_tie_points = tie_points.size();
  const TieAdjustmentResult result = AdjustOnTiePoints(
      RefinementBundleOptions(options, mapper_options), tie_points,
      reconstruction, monitor);
  // The worse outcome of the rounds so far, their iterations summed.
  if (summary->tie_rounds == 0 ||
      static_cast<int>(result.outcome) >
          static_cast<int>(summary->tie_adjustment.outcome)) {
    summary->tie_adjustment.outcome = result.outcome;
  }
  summary->tie_adjustment.iterations += result.iterations;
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
                     colmap::IncrementalMapper* mapper,
                     colmap::Reconstruction* reconstruction,
                     RefinementSummary* summary) {
  const std::vector<colmap::image_t>& reg = reconstruction->RegImageIds();
  if (reg.size() < 2 || reconstruction->NumPoints3D() == 0) return;
  const auto tri_options = mapper_options.Triangulation();
  TieAdjustmentResult& result = summary->all_points_adjustment;
  const colmap::BundleAdjustmentOptions ba_options =
      RefinementBundleOptions(options, mapper_options);
  RepeatWhileChanging(
      mapper_options, *reconstruction, [&]() -> std::optional<size_t> {
        ++summary->all_points_rounds;
        ceres::Solver::Summary ceres_summary;
        if (!SolveWatched(monitor, "cameras and all points", ba_options,
                          GlobalBundleAdjustmentConfig(reg), reconstruction,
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

colmap::BundleAdjustmentConfig GlobalBundleAdjustmentConfig(
    const std::vector<colmap::image_t>& reg_image_ids) {
  colmap::BundleAdjustmentConfig config;
  for (const colmap::image_t image_id : reg_image_ids) {
    config.AddImage(image_id);
  }
  config.SetConstantPose(reg_image_ids[0]);
  config.SetConstantTvec(reg_image_ids[1], {0});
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
    const colmap::IncrementalMapperOptions& mapper_options) {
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
  return ba_options;
}

TieAdjustmentResult AdjustOnTiePoints(
    const colmap::BundleAdjustmentOptions& ba_options,
    const std::unordered_set<colmap::point3D_t>& tie_points,
    colmap::Reconstruction* reconstruction, const RefinementMonitor& monitor) {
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
                    ba_options, GlobalBundleAdjustmentConfig(reg), &subset,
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

RefinementSummary RefineGlobally(
    const GlobalRefinementOptions& model_options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const colmap::DatabaseCache& database_cache,
    colmap::Reconstruction* reconstruction, const RefinementMonitor& monitor) {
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

  AddStep("merged", *reconstruction, timer, monitor, &summary);
  colmap::IncrementalMapper mapper(&database_cache);
  mapper.BeginReconstruction(reconstruction);
  // 1. Every point re-estimated with the merged cameras, nothing filtered:
  // each cluster calibrated its own intrinsics (focal lengths ~1 % apart
  // on nadir blocks) and its own poses of the overlap images, so the merged
  // points disagree with the shared cameras until these are adjusted
  // together, and a filter now would drop good points.
  ReestimatePointsCounted(mapper_options, monitor, reconstruction, &summary);
  UpdatePointErrors(reconstruction);
  AddStep("points re-estimated", *reconstruction, timer, monitor, &summary);
  // 2. The cameras of all clusters adjusted together on tie points. Their
  // reprojection errors do not tell good points from bad yet: a camera that
  // several clusters share (one camera for all images, as COLMAP's reader
  // makes for one drone) keeps the intrinsics of one cluster, so the points
  // of the others reproject badly (12 px mean on a real set) until this BA
  // has adjusted it. An error limit here left the other clusters out of the
  // BA and four in ten of their points to the filter;
  // every point passed its cluster mapper's filters, and the Cauchy loss
  // copes with the rest.
  TiePointOptions first_tie_options = options.tie_points;
  first_tie_options.max_reproj_error = std::numeric_limits<double>::infinity();
  AdjustAndStep(options, first_tie_options, mapper_options, timer, monitor,
                reconstruction, &summary);
  // 3. Points that fit the adjusted cameras, tracks across the borders.
  ReestimateAndFilter(mapper_options, monitor, reconstruction, &summary);
  AddStep("points re-estimated, filtered", *reconstruction, timer, monitor,
          &summary);
  TriangulateAcrossBorders(mapper_options, &mapper);
  CompleteTracks(mapper_options, &mapper);
  ReestimateAndFilter(mapper_options, monitor, reconstruction, &summary);
  AddStep("tracks completed, filtered", *reconstruction, timer, monitor,
          &summary);
  if (options.all_points) {
    // 5. (Optional) COLMAP's global refinement on all points, which has the
    // tracks across the borders too, in place of step 4.
    RefineAllPoints(options, mapper_options, monitor, &mapper, reconstruction,
                    &summary);
  } else {
    // 4. The cameras adjusted again on tie points chosen now, with the
    // tracks across the borders (which step 2 did not have) among them,
    // now within TiePointOptions::max_reproj_error.
    AdjustAndStep(options, options.tie_points, mapper_options, timer,
                  monitor, reconstruction, &summary);
    ReestimateAndFilter(mapper_options, monitor, reconstruction, &summary);
  }
  mapper.FilterImages(mapper_options.Mapper());
  mapper.EndReconstruction(/*discard=*/false);

  UpdatePointErrors(reconstruction);
  AddStep(options.all_points ? "all points adjusted, filtered (final)"
                             : "points re-estimated, filtered (final)",
          *reconstruction, timer, monitor, &summary);
  summary.num_points_after = reconstruction->NumPoints3D();
  summary.reproj_error_after = reconstruction->ComputeMeanReprojectionError();
  double sum_squares = 0;
  size_t count = 0;
  for (const auto& [image_id, centre] : CameraCentres(*reconstruction)) {
    const auto before = centres_before.find(image_id);
    if (before == centres_before.end()) continue;
    const double shift = (centre - before->second).norm();
    sum_squares += shift * shift;
    summary.camera_shift_max = std::max(summary.camera_shift_max, shift);
    ++count;
  }
  summary.camera_shift_rms = count > 0 ? std::sqrt(sum_squares / count) : 0;
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
