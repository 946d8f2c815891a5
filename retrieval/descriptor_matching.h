// Exact nearest-neighbour matching of two images' SIFT descriptors, the
// matching step of every retrieved pair. COLMAP 3.8's CPU matcher builds two
// FLANN kd-trees per pair and searches them approximately (feature/sift.cc,
// MatchSiftFeaturesCPUFLANN); here every dot product of a tile of the two
// images is computed exactly at once, and one pass over the tile keeps the
// two best of every row and every column. The result is that of COLMAP's
// exact reference, MatchSiftFeaturesCPUBruteForce: the same ratio test,
// distance threshold and cross check on the same integer similarities, the
// same first-index choice among equal bests.
//
// Two kernels compute the tiles, with the same result:
// - int8: AVX-512 VNNI integer dot products (64 multiply-adds per
//   instruction; 4x the float rate) on CPUs that have them. The second
//   image's entries are split into min(v, 127), a signed byte, plus the rare
//   remainder of entries >= 128, added back exactly row by row.
// - float: one BLAS sgemm per tile. Entries are integers below 256, so each
//   product and partial sum is an integer below 2^24, exact in float.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

// One descriptor per row, entries 0..255 (COLMAP's FeatureDescriptors).
using ByteMatrix =
    Eigen::Matrix<uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// How similarity tiles are computed; kAuto is int8 where the CPU has AVX-512
// VNNI (and the dimension is a multiple of 4), float otherwise.
enum class SimilarityKernel { kAuto, kInt8, kFloat };

// Whether this CPU runs the int8 kernel.
bool Int8KernelAvailable();

// One image's descriptors, prepared once for the kernel of all its pairs.
class MatchableDescriptors {
 public:
  // kInt8 on a CPU without VNNI, or with a dimension not a multiple of 4,
  // falls back to kFloat.
  explicit MatchableDescriptors(const ByteMatrix& descriptors,
                                SimilarityKernel kernel = SimilarityKernel::kAuto);

  Eigen::Index NumRows() const { return num_rows_; }
  int Dim() const { return dim_; }
  SimilarityKernel Kernel() const { return kernel_; }
  // Memory held, for cache accounting.
  size_t NumBytes() const;

 private:
  friend class TileComputer;
  Eigen::Index num_rows_ = 0;
  int dim_ = 0;
  SimilarityKernel kernel_ = SimilarityKernel::kFloat;
  FloatMatrix floats_;  // kFloat
  // kInt8, as the first image of a pair: the bytes, rows padded to 4.
  std::vector<uint8_t> bytes_;
  // kInt8, as the second image: min(v, 127) in blocks of 16 rows, each block
  // 4 entries of each row per 64 bytes (the VNNI operand order), rows
  // padded to 64.
  std::vector<int8_t> packed_;
  // kInt8: the rows with entries >= 128 and, per such entry, (column,
  // v - 127), by increasing row.
  std::vector<std::pair<int, std::vector<std::pair<int, int>>>> high_;
};

// COLMAP's SiftMatchingOptions fields that decide a descriptor match.
struct DescriptorMatchingOptions {
  // SiftMatching.max_ratio: best / second-best angle must be below it, (0, inf).
  float max_ratio = 0.8f;
  // SiftMatching.max_distance: largest angle of a match in radians, (0, inf).
  float max_distance = 0.7f;
  // SiftMatching.cross_check: keep a match only if it is mutual.
  bool cross_check = true;
  // Rows of the first and second image per tile (a tile of floats is
  // tile_rows1 * tile_rows2 * 4 bytes), > 0; the int8 kernel rounds them up
  // to multiples of 4 and 64. Speed only, not the result.
  int tile_rows1 = 256;
  int tile_rows2 = 1024;
  bool Check() const;
};

// Matches (row of descriptors1, row of descriptors2), by increasing first
// row. Throws std::invalid_argument when the two differ in dimension or
// kernel.
std::vector<std::pair<int, int>> MatchDescriptorsExact(
    const DescriptorMatchingOptions& options,
    const MatchableDescriptors& descriptors1,
    const MatchableDescriptors& descriptors2);

}  // namespace retrieval
}  // namespace colmap_ext
