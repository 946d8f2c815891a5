// Exact nearest-neighbour matching of two images' SIFT descriptors, the
// matching step of every retrieved pair. COLMAP 3.8's CPU matcher builds two
// FLANN kd-trees per pair and searches them approximately (feature/sift.cc,
// MatchSiftFeaturesCPUFLANN); here one BLAS sgemm per tile gives every dot
// product exactly (descriptor entries are integers below 256, so each product
// and partial sum is an integer below 2^24, exact in float), and one pass over
// each tile keeps the two best of every row and every column. The result is
// that of COLMAP's exact reference, MatchSiftFeaturesCPUBruteForce: the same
// ratio test, distance threshold and cross check on the same integer
// similarities, the same first-index choice among equal bests.
#pragma once

#include <utility>
#include <vector>

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

// COLMAP's SiftMatchingOptions fields that decide a descriptor match.
struct DescriptorMatchingOptions {
  // SiftMatching.max_ratio: best / second-best angle must be below it, (0, inf).
  float max_ratio = 0.8f;
  // SiftMatching.max_distance: largest angle of a match in radians, (0, inf).
  float max_distance = 0.7f;
  // SiftMatching.cross_check: keep a match only if it is mutual.
  bool cross_check = true;
  // Rows of the first and second image per sgemm tile (a tile of floats is
  // tile_rows1 * tile_rows2 * 4 bytes); > 0. Speed only, not the result.
  int tile_rows1 = 256;
  int tile_rows2 = 1024;
  bool Check() const;
};

// Matches (row of descriptors1, row of descriptors2), by increasing first
// row. Descriptors are one per row, SIFT entries 0..255 as floats (COLMAP's
// uint8 descriptors cast), both with the same number of columns. Throws
// std::invalid_argument when the column counts differ.
std::vector<std::pair<int, int>> MatchDescriptorsExact(
    const DescriptorMatchingOptions& options, const FloatMatrix& descriptors1,
    const FloatMatrix& descriptors2);

}  // namespace retrieval
}  // namespace colmap_ext
