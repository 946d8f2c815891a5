// The final global bundle adjustment of the merged model (paper Sec. III.E
// step 4), which COLMAP's hierarchical_mapper lacks. In order:
//  1. COLMAP's track completion, merging and re-triangulation create the
//     tracks across cluster borders; points are re-estimated and filtered.
//  2. Tie points are selected (tie_points.h) and all cameras and intrinsics
//     are bundle-adjusted on them (COLMAP's BundleAdjuster).
//  3. Every point is re-estimated with the final cameras, tracks completed
//     again, points filtered as COLMAP's mapper does at its end, bad images
//     filtered, so every point of the written model fits the final cameras.
#pragma once

#include "base/database_cache.h"
#include "base/reconstruction.h"
#include "controllers/incremental_mapper.h"
#include "parallel_sfm/tie_points.h"

namespace colmap_ext {
namespace parallel_sfm {

struct GlobalRefinementOptions {
  // Skip the whole step (to measure what it buys).
  bool enabled = true;
  TiePointOptions tie_points;

  [[nodiscard]] bool Check() const { return tie_points.Check(); }
};

struct RefinementSummary {
  size_t num_points_before = 0;
  size_t num_tie_points = 0;
  size_t num_points_after = 0;
  double reproj_error_before = 0;
  double reproj_error_after = 0;
  bool ba_converged = false;
  double seconds = 0;
};

// `mapper_options` supplies the bundle-adjustment, triangulation and filter
// settings, as for COLMAP's mapper; `database_cache` must hold every image
// of `reconstruction` with its correspondences.
[[nodiscard]] RefinementSummary RefineGlobally(
    const GlobalRefinementOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const colmap::DatabaseCache& database_cache,
    colmap::Reconstruction* reconstruction);

}  // namespace parallel_sfm
}  // namespace colmap_ext
