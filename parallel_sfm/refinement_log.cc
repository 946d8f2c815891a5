#include "parallel_sfm/refinement_log.h"

#include <iostream>
#include <memory>
#include <string>
#include <utility>

#include "common/progress.h"
#include "util/misc.h"

namespace colmap_ext {
namespace parallel_sfm {

RefinementMonitor RefinementLines(StopCallback stop) {
  RefinementMonitor monitor;
  monitor.stop = std::move(stop);
  // Each step as it is done, and a line at most every 30 s within a bundle
  // adjustment (an iteration takes ~4 s at 1,000 images, longer above).
  monitor.on_step = [](const RefinementStep& step) {
    std::cout << colmap::StringPrintf(
                     "    %-40s %8zu points, track %.2f, %.3f px, at %.1f s",
                     (step.name + ":").c_str(), step.num_points,
                     step.mean_track_length, step.reproj_error, step.seconds)
              << std::endl;
  };
  auto throttle = std::make_shared<LineThrottle>();
  monitor.on_iteration = [throttle](const std::string& adjustment,
                                    const int iterations,
                                    const int max_iterations,
                                    const double seconds) {
    if (iterations == 0) {
      throttle->Restart();  // a new bundle adjustment, its clock at 0
      return;
    }
    if (!throttle->Due(seconds)) return;
    std::cout << colmap::StringPrintf(
                     "    Bundle adjustment of the %s: iteration %d of at most "
                     "%d, %s so far, %s per iteration",
                     adjustment.c_str(), iterations, max_iterations,
                     DurationText(seconds).c_str(),
                     DurationText(seconds / iterations).c_str())
              << std::endl;
  };
  return monitor;
}

void PrintRefinement(const RefinementSummary& s,
                     const colmap::IncrementalMapper::Options& mapper,
                     const int colmap_refinement_max_images) {
  std::cout << colmap::StringPrintf(
                   "  %zu tie points of %zu; points %zu -> %zu; mean reprojection "
                   "error %.3f -> %.3f px; %.1fs",
                   s.num_tie_points, s.num_points_before, s.num_points_before,
                   s.num_points_after, s.reproj_error_before,
                   s.reproj_error_after, s.seconds)
            << std::endl;
  std::cout << colmap::StringPrintf(
                   "  Tie-point BAs (%d): %s after %d iterations in all; "
                   "point re-estimation: %d of %d passes converged",
                   s.tie_rounds, TieAdjustmentText(s.tie_adjustment.outcome),
                   s.tie_adjustment.iterations,
                   s.point_passes - s.point_passes_not_converged,
                   s.point_passes)
            << std::endl;
  std::cout << colmap::StringPrintf(
                   "  Points dropped by the filters: %zu for reprojection "
                   "error > %.1f px, %zu for triangulation angle < %.1f deg",
                   s.points_dropped_reprojection,
                   mapper.filter_max_reproj_error,
                   s.points_dropped_angle,
                   mapper.filter_min_tri_angle)
            << std::endl;
  if (s.colmap_refinement) {
    std::cout << colmap::StringPrintf(
                     "  COLMAP's refinement (all points, squared loss, to "
                     "convergence), as for every model of up to %d images "
                     "(ParallelMapping.colmap_refinement_max_images)",
                     colmap_refinement_max_images)
              << std::endl;
  }
  if (s.all_points_rounds > 0) {
    std::cout << "  Global refinement on all points: "
              << s.all_points_rounds << " rounds, the last BA "
              << TieAdjustmentText(s.all_points_adjustment.outcome) << "; "
              << s.all_points_adjustment.iterations << " iterations in all"
              << std::endl;
  }
  if (s.tie_adjustment.outcome != TieAdjustment::kConverged) {
    std::cerr << "WARNING: the final bundle adjustment on tie points "
              << TieAdjustmentText(s.tie_adjustment.outcome)
              << "; the model is written as it is. Raise "
                 "--Mapper.ba_global_max_num_iterations (or check the "
                 "model's registered images) and run again."
              << std::endl;
  }
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
