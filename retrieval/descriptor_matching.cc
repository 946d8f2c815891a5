#include "retrieval/descriptor_matching.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "retrieval/blas.h"
#include "util/logging.h"

namespace colmap_ext {
namespace retrieval {
namespace {

// The two largest similarities seen so far of one row or column, and where
// the largest is, updated as COLMAP's FindBestMatchesOneWayBruteForce does:
// starting from 0 (a similarity of 0 is never a match), a strictly larger
// value takes the lead, so the first of equal bests wins.
struct TopTwo {
  std::vector<float> best, second;
  std::vector<int> index;
  explicit TopTwo(const Eigen::Index n) : best(n, 0.f), second(n, 0.f), index(n, -1) {}
  void Update(const Eigen::Index k, const float value, const int at) {
    if (value > best[k]) {
      second[k] = best[k];
      best[k] = value;
      index[k] = at;
    } else if (value > second[k]) {
      second[k] = value;
    }
  }
};

// COLMAP's ratio and distance tests on one row's or column's two best
// similarities (feature/sift.cc): the index of the match, or -1.
std::vector<int> OneWayMatches(const TopTwo& top, const float max_ratio,
                               const float max_distance) {
  // SIFT descriptor vectors are normalized to length 512.
  const float kDistNorm = 1.0f / (512.0f * 512.0f);
  std::vector<int> matches(top.index.size(), -1);
  for (size_t k = 0; k < matches.size(); ++k) {
    if (top.index[k] == -1) continue;
    const float best = std::acos(std::min(kDistNorm * top.best[k], 1.0f));
    if (best > max_distance) continue;
    const float second = std::acos(std::min(kDistNorm * top.second[k], 1.0f));
    if (best >= max_ratio * second) continue;
    matches[k] = top.index[k];
  }
  return matches;
}

// One tile of similarities, tile(j, i) = descriptors2[j0 + j] .
// descriptors1[i0 + i], column-major: column i is row i0 + i's similarities
// to rows j0.. of the second image, contiguous for the scan.
void ComputeTile(const FloatMatrix& descriptors1, const Eigen::Index i0,
                 const int rows1, const FloatMatrix& descriptors2,
                 const Eigen::Index j0, const int rows2, float* tile) {
  const int dim = static_cast<int>(descriptors1.cols());
  const char trans_a = 'T', trans_b = 'N';
  const float alpha = 1, beta = 0;
  sgemm_(&trans_a, &trans_b, &rows2, &rows1, &dim, &alpha,
         descriptors2.data() + j0 * dim, &dim, descriptors1.data() + i0 * dim,
         &dim, &beta, tile, &rows2);
}

// Whether any of kRun similarities beats the row's second best or its
// column's: rare after the first rows, so the scan tests a run at once (a
// branch-free loop the compiler vectorises) before it updates one by one.
constexpr int kRun = 16;
__attribute__((always_inline)) inline bool AnyAbove(const float* values,
                                                    const float row_second,
                                                    const float* column_second) {
  int any = 0;
#pragma omp simd reduction(| : any)
  for (int k = 0; k < kRun; ++k) {
    any |= (values[k] > row_second) | (values[k] > column_second[k]);
  }
  return any != 0;
}

// Without a cross check the columns' seconds are +inf: the gate is the
// row's alone and no column is updated. Compiled for AVX-512 and AVX2 too,
// picked at run time: the gate's 16 compares are then one or two
// instructions (a quarter of the pair's time with SSE2 only).
__attribute__((target_clones("avx512f", "avx2", "default")))
void ScanTile(const float* tile, const Eigen::Index i0, const int rows1,
              const Eigen::Index j0, const int rows2, const bool columns_too,
              TopTwo* rows, TopTwo* columns) {
  for (int i = 0; i < rows1; ++i) {
    const float* values = tile + static_cast<Eigen::Index>(i) * rows2;
    const Eigen::Index row = i0 + i;
    const float* column_second = columns->second.data() + j0;
    for (int begin = 0; begin < rows2; begin += kRun) {
      const int n = std::min(kRun, rows2 - begin);
      if (n == kRun &&
          !AnyAbove(values + begin, rows->second[row], column_second + begin)) {
        continue;
      }
      for (int k = begin; k < begin + n; ++k) {
        rows->Update(row, values[k], static_cast<int>(j0 + k));
        if (columns_too) columns->Update(j0 + k, values[k], static_cast<int>(row));
      }
    }
  }
}

}  // namespace

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool DescriptorMatchingOptions::Check() const {
  CHECK_OPTION_GT(max_ratio, 0.0);
  CHECK_OPTION_GT(max_distance, 0.0);
  CHECK_OPTION_GT(tile_rows1, 0);
  CHECK_OPTION_GT(tile_rows2, 0);
  return true;
}

std::vector<std::pair<int, int>> MatchDescriptorsExact(
    const DescriptorMatchingOptions& options, const FloatMatrix& descriptors1,
    const FloatMatrix& descriptors2) {
  CHECK(options.Check());
  if (descriptors1.cols() != descriptors2.cols()) {
    throw std::invalid_argument(
        "descriptors of " + std::to_string(descriptors1.cols()) + " and " +
        std::to_string(descriptors2.cols()) + " dimensions cannot be matched");
  }
  const Eigen::Index n1 = descriptors1.rows(), n2 = descriptors2.rows();
  std::vector<std::pair<int, int>> matches;
  if (n1 == 0 || n2 == 0 || descriptors1.cols() == 0) return matches;

  TopTwo rows(n1), columns(n2);
  if (!options.cross_check) columns.second.assign(n2, INFINITY);
  const Eigen::Index tile1 = options.tile_rows1, tile2 = options.tile_rows2;
  std::vector<float> tile(static_cast<size_t>(std::min(tile1, n1) * std::min(tile2, n2)));
  // Row tiles in order, and within each the column tiles in order: every row
  // sees its columns, and every column its rows, by increasing index.
  for (Eigen::Index i0 = 0; i0 < n1; i0 += tile1) {
    const int rows1 = static_cast<int>(std::min(tile1, n1 - i0));
    for (Eigen::Index j0 = 0; j0 < n2; j0 += tile2) {
      const int rows2 = static_cast<int>(std::min(tile2, n2 - j0));
      ComputeTile(descriptors1, i0, rows1, descriptors2, j0, rows2, tile.data());
      ScanTile(tile.data(), i0, rows1, j0, rows2, options.cross_check, &rows,
               &columns);
    }
  }

  const std::vector<int> matches12 =
      OneWayMatches(rows, options.max_ratio, options.max_distance);
  std::vector<int> matches21;
  if (options.cross_check) {
    matches21 = OneWayMatches(columns, options.max_ratio, options.max_distance);
  }
  for (Eigen::Index i1 = 0; i1 < n1; ++i1) {
    const int i2 = matches12[i1];
    if (i2 == -1) continue;
    if (options.cross_check && matches21[i2] != i1) continue;
    matches.emplace_back(static_cast<int>(i1), i2);
  }
  return matches;
}

}  // namespace retrieval
}  // namespace colmap_ext
