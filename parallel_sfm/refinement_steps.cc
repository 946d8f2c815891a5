#include "parallel_sfm/refinement_steps.h"

#include <limits>
#include <optional>
#include <string>
#include <unordered_set>
#include <utility>

#include "common/stop.h"
#include "util/timer.h"

namespace colmap_ext {
namespace parallel_sfm {
namespace {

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

}  // namespace

bool Converged(const ceres::Solver::Summary& summary) {
  const auto termination = summary.termination_type;
  return termination == ceres::CONVERGENCE || termination == ceres::USER_SUCCESS;
}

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

namespace {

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

}  // namespace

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

// Recomputes every point's mean reprojection error (BA leaves the stored
// errors stale) without filtering anything.
void UpdatePointErrors(colmap::Reconstruction* reconstruction) {
  reconstruction->FilterAllPoints3D(std::numeric_limits<double>::max(), 0.0);
}

namespace {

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

}  // namespace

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

}  // namespace parallel_sfm
}  // namespace colmap_ext
