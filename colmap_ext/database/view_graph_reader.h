// Builds the weighted view graph of parallel_sfm from a COLMAP database: a
// vertex per image, an edge per verified pair, with the pair's inlier count
// and the convex hulls of its inlier keypoints (paper Eqs. (5)-(7)).
#pragma once

#include <string>
#include <vector>

#include "base/database.h"
#include "parallel_sfm/view_graph.h"

namespace colmap_ext {

struct DatabaseViewGraph {
  parallel_sfm::ViewGraph graph;
  std::vector<std::string> image_names;  // per vertex
  // Per vertex, the image's position prior as stored (images.prior_tx, ty,
  // tz; NaN where NULL).
  std::vector<Eigen::Vector3d> tvec_priors;
  size_t num_verified_pairs = 0;         // two-view geometries with inliers
};

// Reads images (with their priors), cameras (for the image areas), two-view geometries and the
// keypoints of the images that have verified pairs. Never writes.
DatabaseViewGraph ReadViewGraph(const colmap::Database& database,
                                const parallel_sfm::ViewGraphOptions& options);

}  // namespace colmap_ext
