// Tie-point selection for the final global bundle adjustment (paper Sec.
// III.E step 4, after Chen et al. 2020): a subset of the 3D points chosen by
// reprojection error, track length (overlap degree), coverage of each image
// (a grid of cells) and a cap per image.
#pragma once

#include <unordered_set>

#include "base/reconstruction.h"

namespace colmap_ext {
namespace parallel_sfm {

struct TiePointOptions {
  // Points whose mean reprojection error exceeds this (px) are not used, > 0.
  double max_reproj_error = 2.0;
  // Minimum track length (images observing the point), >= 2.
  int min_track_length = 3;
  // Each image is divided into grid_size x grid_size cells, >= 1.
  int grid_size = 8;
  // Points selected per image at most (observations counted), >= 1; each
  // cell takes at most max_points_per_image / grid_size^2 of them.
  int max_points_per_image = 512;

  [[nodiscard]] bool Check() const;
};

// Greedy: candidates ordered by track length (longest first), then by
// reprojection error; a candidate is taken when at least one of its
// observations falls in a cell that is not yet full, in an image that has not
// reached its cap. Points with a track of 2 are used only where the longer
// tracks leave an image with fewer than 30 tie points.
std::unordered_set<colmap::point3D_t> SelectTiePoints(
    const colmap::Reconstruction& reconstruction,
    const TiePointOptions& options);

}  // namespace parallel_sfm
}  // namespace colmap_ext
