// Tie-point selection for the final global bundle adjustment (paper Sec.
// III.E step 4, after Chen et al. 2020): a subset of the 3D points chosen by
// reprojection error, track length (overlap degree), coverage of each image
// (a grid of cells) and a cap per image.
#pragma once

#include <limits>
#include <unordered_set>

#include "base/reconstruction.h"

namespace colmap_ext {
namespace parallel_sfm {

struct TiePointOptions {
  // Points whose mean reprojection error exceeds this (px, > 0) are not
  // used. Infinite by default: the refinement chooses its tie points right
  // after the merge, when a camera that several clusters share still has
  // one cluster's intrinsics and the errors do not yet tell good points
  // from bad (global_refinement.h); the error still orders the candidates.
  double max_reproj_error = std::numeric_limits<double>::infinity();
  // Minimum track length (images observing the point), >= 2.
  int min_track_length = 3;
  // Each image is divided into grid_size x grid_size cells, >= 1.
  int grid_size = 8;
  // Points selected per image at most (observations counted), >= 1; each
  // cell takes at most max_points_per_image / grid_size^2 of them. 2048
  // because 512 left a dome in a 1,000-image nadir block (camera centres
  // 0.184 m RMS from the truth; 2048: 0.061 m for 31 s more BA).
  int max_points_per_image = 2048;
  // Every image gets at least this many tie points where it has them, over
  // the caps, so that no camera is left unconstrained, >= 0.
  int min_points_per_image = 50;

  [[nodiscard]] bool Check() const;
};

// Greedy: candidates ordered by track length (longest first), then by
// reprojection error; a candidate is taken when each of its observations
// falls in a cell that is not yet full (each cell takes at most
// max_points_per_image / grid_size^2 points, so each image at most
// max_points_per_image). Points with shorter tracks than min_track_length
// (but >= 2) are then used only to fill cells that are still empty. Last,
// images with fewer than min_points_per_image tie points take their best
// remaining points regardless of the caps.
std::unordered_set<colmap::point3D_t> SelectTiePoints(
    const colmap::Reconstruction& reconstruction,
    const TiePointOptions& options);

}  // namespace parallel_sfm
}  // namespace colmap_ext
