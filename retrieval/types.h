// The core types of the retrieval library and of the matching built on it:
// matrices of vectors, image pairs (by FeatureSource index or by COLMAP
// image id) and verified pairs.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace colmap_ext {
namespace retrieval {

// One row per vector (a local descriptor, a word, a global descriptor).
using FloatMatrix =
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Image pairs as indices into the FeatureSource, first < second, sorted,
// without duplicates.
using ImageIndexPairs = std::vector<std::pair<int, int>>;

// Image pairs as COLMAP image ids.
using ImageIdPairs = std::vector<std::pair<uint32_t, uint32_t>>;

// A pair that COLMAP's verification accepted, with its inlier count.
struct VerifiedPair {
  uint32_t image_id1 = 0;
  uint32_t image_id2 = 0;
  int num_inliers = 0;
};

}  // namespace retrieval
}  // namespace colmap_ext
