// The steps of the final refinement (global_refinement.h) that are COLMAP
// calls: a bundle adjustment under the refinement's monitor, every point
// re-estimated with the cameras held, COLMAP's mapper filter, and its
// triangulation and track completion across the cluster borders.
#pragma once

#include <optional>
#include <string>

#include "optim/bundle_adjustment.h"
#include "parallel_sfm/global_refinement.h"
#include "sfm/incremental_mapper.h"

namespace colmap_ext {
namespace parallel_sfm {

// Ceres stopped on its own convergence test (or a callback's success).
bool Converged(const ceres::Solver::Summary& summary);

// COLMAP's BundleAdjuster on `config` under the monitor (`name`: what it
// adjusts): Solve()'s result, its Ceres summary in *summary. Throws Stopped
// when the monitor stopped it.
bool SolveWatched(const RefinementMonitor& monitor, const std::string& name,
                  colmap::BundleAdjustmentOptions ba_options,
                  const colmap::BundleAdjustmentConfig& config,
                  colmap::Reconstruction* reconstruction,
                  ceres::Solver::Summary* summary);

// Recomputes every point's mean reprojection error (BA leaves the stored
// errors stale) without filtering anything.
void UpdatePointErrors(colmap::Reconstruction* reconstruction);

// COLMAP's mapper filter (IncrementalMapper::FilterPoints: reprojection
// error, then triangulation angle, over all points), each half counted;
// returns the filtered observations.
size_t FilterPoints(const colmap::IncrementalMapperOptions& mapper_options,
                    colmap::Reconstruction* reconstruction,
                    RefinementSummary* summary);

// Re-estimates the points with the cameras held and filters them as
// COLMAP's mapper does, until few observations change.
void ReestimateAndFilter(const colmap::IncrementalMapperOptions& mapper_options,
                         const RefinementMonitor& monitor,
                         colmap::Reconstruction* reconstruction,
                         RefinementSummary* summary);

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

// COLMAP's track completion, merging and re-triangulation: they create the
// tracks that cross cluster borders, which the cluster models lack.
void CompleteTracks(const colmap::IncrementalMapperOptions& mapper_options,
                    colmap::IncrementalMapper* mapper);

// COLMAP's triangulation of each registered image, as its mapper does when
// it registers one: the correspondences between images of different
// clusters that no cluster model triangulated become tracks.
void TriangulateAcrossBorders(const colmap::IncrementalMapperOptions& mapper_options,
                              colmap::IncrementalMapper* mapper);

}  // namespace parallel_sfm
}  // namespace colmap_ext
