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

bool Converged(const colmap::BundleAdjuster& adjuster) {
  const auto termination = adjuster.Summary().termination_type;
  return termination == ceres::CONVERGENCE || termination == ceres::USER_SUCCESS;
}

// Every point re-estimated with all cameras held fixed; false when Ceres
// did not converge.
bool ReestimatePoints(const colmap::IncrementalMapperOptions& mapper_options,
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
  colmap::BundleAdjuster adjuster(ba_options, config);
  return adjuster.Solve(reconstruction) && Converged(adjuster);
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
    colmap::Reconstruction* reconstruction, RefinementSummary* summary) {
  ++summary->point_passes;
  if (!ReestimatePoints(mapper_options, reconstruction)) {
    ++summary->point_passes_not_converged;
  }
}

// Re-estimates the points with the cameras held and filters them as
// COLMAP's mapper does, until few observations change.
void ReestimateAndFilter(const colmap::IncrementalMapperOptions& mapper_options,
                         colmap::Reconstruction* reconstruction,
                         RefinementSummary* summary) {
  RepeatWhileChanging(mapper_options, *reconstruction,
                      [&]() -> std::optional<size_t> {
                        ReestimatePointsCounted(mapper_options, reconstruction,
                                                summary);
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

void AddStep(const std::string& name,
             const colmap::Reconstruction& reconstruction,
             const colmap::Timer& timer, RefinementSummary* summary) {
  RefinementStep step;
  step.name = name;
  step.seconds = timer.ElapsedSeconds();
  step.num_points = reconstruction.NumPoints3D();
  step.num_observations = reconstruction.ComputeNumObservations();
  step.mean_track_length = reconstruction.ComputeMeanTrackLength();
  step.reproj_error = reconstruction.ComputeMeanReprojectionError();
  summary->steps.push_back(step);
}

// One bundle adjustment of all cameras on freshly selected tie points,
// counted in `summary` (TieAdjustment is ordered from best to worst).
void AdjustAndStep(const GlobalRefinementOptions& options,
                   const TiePointOptions& tie_options,
                   const colmap::IncrementalMapperOptions& mapper_options,
                   const colmap::Timer& timer,
                   colmap::Reconstruction* reconstruction,
                   RefinementSummary* summary) {
  UpdatePointErrors(reconstruction);
  const auto tie_points = SelectTiePoints(*reconstruction, tie_options);
  summary->num_tie_points = tie_points.size();
  const TieAdjustmentResult result = AdjustOnTiePoints(
      RefinementBundleOptions(options, mapper_options), tie_points,
      reconstruction);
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
          *reconstruction, timer, summary);
}

// COLMAP's global refinement as its mapper ends a reconstruction
// (IterativeGlobalRefinement, controllers/incremental_mapper.cc): all
// cameras and points adjusted together with the global BA's gauge, tracks
// completed and merged, points filtered, repeated until at most
// ba_global_max_refinement_change of the observations change.
void RefineAllPoints(const GlobalRefinementOptions& options,
                     const colmap::IncrementalMapperOptions& mapper_options,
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
        colmap::BundleAdjuster adjuster(ba_options, GlobalBundleAdjustmentConfig(reg));
        ++summary->all_points_rounds;
        if (!adjuster.Solve(reconstruction)) {
          result.outcome = TieAdjustment::kFailed;
          return std::nullopt;
        }
        result.iterations +=
            static_cast<int>(adjuster.Summary().iterations.size());
        result.outcome = Converged(adjuster) ? TieAdjustment::kConverged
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

bool GlobalRefinementOptions::Check() const {
  CHECK_OPTION_GE(cauchy_scale, 0.0);
  CHECK_OPTION_GE(function_tolerance, 0.0);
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
  return ba_options;
}

TieAdjustmentResult AdjustOnTiePoints(
    const colmap::BundleAdjustmentOptions& ba_options,
    const std::unordered_set<colmap::point3D_t>& tie_points,
    colmap::Reconstruction* reconstruction) {
  TieAdjustmentResult result;
  colmap::Reconstruction subset = *reconstruction;
  for (const colmap::point3D_t id : reconstruction->Point3DIds()) {
    if (tie_points.count(id) == 0) subset.DeletePoint3D(id);
  }
  const std::vector<colmap::image_t>& reg = subset.RegImageIds();
  if (reg.size() < 2 || subset.NumPoints3D() == 0) return result;
  colmap::BundleAdjuster adjuster(ba_options, GlobalBundleAdjustmentConfig(reg));
  if (!adjuster.Solve(&subset)) return result;
  result.iterations = static_cast<int>(adjuster.Summary().iterations.size());
  if (adjuster.Summary().termination_type == ceres::FAILURE) {
    result.outcome = TieAdjustment::kFailed;
    return result;
  }
  result.outcome = Converged(adjuster) ? TieAdjustment::kConverged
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
    const GlobalRefinementOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const colmap::DatabaseCache& database_cache,
    colmap::Reconstruction* reconstruction) {
  colmap::Timer timer;
  timer.Start();
  RefinementSummary summary;
  UpdatePointErrors(reconstruction);
  summary.num_points_before = reconstruction->NumPoints3D();
  summary.reproj_error_before = reconstruction->ComputeMeanReprojectionError();
  const std::unordered_map<colmap::image_t, Eigen::Vector3d> centres_before =
      CameraCentres(*reconstruction);

  AddStep("merged", *reconstruction, timer, &summary);
  colmap::IncrementalMapper mapper(&database_cache);
  mapper.BeginReconstruction(reconstruction);
  // 1. Every point re-estimated with the merged cameras, nothing filtered:
  // each cluster calibrated its own intrinsics (focal lengths ~1 % apart
  // on nadir blocks) and its own poses of the overlap images, so the merged
  // points disagree with the shared cameras until these are adjusted
  // together, and a filter now would drop good points.
  ReestimatePointsCounted(mapper_options, reconstruction, &summary);
  UpdatePointErrors(reconstruction);
  AddStep("points re-estimated", *reconstruction, timer, &summary);
  // 2. The cameras of all clusters adjusted together on tie points. Their
  // reprojection errors do not tell good points from bad yet: a camera that
  // several clusters share (one camera for all images, as COLMAP's reader
  // makes for one drone) keeps the intrinsics of one cluster, so the points
  // of the others reproject badly (brighton, 2 clusters: 12 px mean) until
  // this BA has adjusted it. An error limit here left the other clusters
  // out of the BA and their points to the filter (7,433 -> 4,585 points);
  // every point passed its cluster mapper's filters, and the Cauchy loss
  // copes with the rest.
  TiePointOptions first_tie_options = options.tie_points;
  first_tie_options.max_reproj_error = std::numeric_limits<double>::infinity();
  AdjustAndStep(options, first_tie_options, mapper_options, timer,
                reconstruction, &summary);
  // 3. Points that fit the adjusted cameras, tracks across the borders.
  ReestimateAndFilter(mapper_options, reconstruction, &summary);
  AddStep("points re-estimated, filtered", *reconstruction, timer, &summary);
  TriangulateAcrossBorders(mapper_options, &mapper);
  CompleteTracks(mapper_options, &mapper);
  ReestimateAndFilter(mapper_options, reconstruction, &summary);
  AddStep("tracks completed, filtered", *reconstruction, timer, &summary);
  if (options.all_points) {
    // 5. (Optional) COLMAP's global refinement on all points, which has the
    // tracks across the borders too, in place of step 4.
    RefineAllPoints(options, mapper_options, &mapper, reconstruction,
                    &summary);
  } else {
    // 4. The cameras adjusted again on tie points chosen now, with the
    // tracks across the borders (which step 2 did not have) among them,
    // now within TiePointOptions::max_reproj_error.
    AdjustAndStep(options, options.tie_points, mapper_options, timer,
                  reconstruction, &summary);
    ReestimateAndFilter(mapper_options, reconstruction, &summary);
  }
  mapper.FilterImages(mapper_options.Mapper());
  mapper.EndReconstruction(/*discard=*/false);

  UpdatePointErrors(reconstruction);
  AddStep(options.all_points ? "all points adjusted, filtered (final)"
                             : "points re-estimated, filtered (final)",
          *reconstruction, timer, &summary);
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
