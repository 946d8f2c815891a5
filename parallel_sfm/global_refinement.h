// The final global bundle adjustment of the merged model (paper Sec. III.E
// step 4), which COLMAP's hierarchical_mapper lacks: BA of all cameras on the
// selected tie points, then every other point re-estimated with the cameras
// fixed, then COLMAP's own end-of-mapping steps (complete and merge tracks,
// re-triangulate, filter points and images) so that every point of the
// written model is consistent with the final cameras.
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
