#include "retrieval/descriptor_matching.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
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
void ScanTile(const float* tile, const int stride, const Eigen::Index i0,
              const int rows1, const Eigen::Index j0, const int rows2,
              const bool columns_too, TopTwo* rows, TopTwo* columns) {
  for (int i = 0; i < rows1; ++i) {
    const float* values = tile + static_cast<Eigen::Index>(i) * stride;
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

bool Int8KernelAvailable() {
  static const bool available = __builtin_cpu_supports("avx512f") &&
                                __builtin_cpu_supports("avx512bw") &&
                                __builtin_cpu_supports("avx512vnni");
  return available;
}

namespace {

constexpr int kRowsPerStep = 4;  // first-image rows per int8 micro-kernel
constexpr int kBlockRows = 16;   // second-image rows per VNNI operand
constexpr int kColumnsPerStep = 4 * kBlockRows;

Eigen::Index RoundUp(const Eigen::Index n, const Eigen::Index multiple) {
  return (n + multiple - 1) / multiple * multiple;
}

}  // namespace

MatchableDescriptors::MatchableDescriptors(const ByteMatrix& descriptors,
                                           const SimilarityKernel kernel)
    : num_rows_(descriptors.rows()), dim_(static_cast<int>(descriptors.cols())) {
  const bool int8 = kernel != SimilarityKernel::kFloat && Int8KernelAvailable() &&
                    dim_ % 4 == 0;
  if (!int8) {
    kernel_ = SimilarityKernel::kFloat;
    floats_ = descriptors.cast<float>();
    return;
  }
  kernel_ = SimilarityKernel::kInt8;
  bytes_.assign(RoundUp(num_rows_, kRowsPerStep) * dim_, 0);
  if (num_rows_ > 0) std::memcpy(bytes_.data(), descriptors.data(), num_rows_ * dim_);
  packed_.assign(RoundUp(num_rows_, kColumnsPerStep) * dim_, 0);
  for (Eigen::Index j = 0; j < num_rows_; ++j) {
    int8_t* block = packed_.data() + (j / kBlockRows) * kBlockRows * dim_;
    const int lane = static_cast<int>(j % kBlockRows);
    std::vector<std::pair<int, int>> high;
    for (int k = 0; k < dim_; ++k) {
      const int v = descriptors(j, k);
      block[(k / 4) * 4 * kBlockRows + lane * 4 + k % 4] =
          static_cast<int8_t>(std::min(v, 127));
      if (v > 127) high.emplace_back(k, v - 127);
    }
    if (!high.empty()) high_.emplace_back(static_cast<int>(j), std::move(high));
  }
}

size_t MatchableDescriptors::NumBytes() const {
  size_t high = 0;
  for (const auto& row : high_) high += row.second.size() * sizeof(row.second[0]);
  return floats_.size() * sizeof(float) + bytes_.size() + packed_.size() + high;
}

// Fills tiles of similarities: tile[i * stride + j] = descriptors1 row i0 + i
// . descriptors2 row j0 + j, for i < rows1, j < rows2.
class TileComputer {
 public:
  TileComputer(const MatchableDescriptors& first, const MatchableDescriptors& second)
      : first_(first), second_(second) {}

  // The tile's row stride for `rows2` columns.
  int Stride(const int rows2) const {
    return first_.kernel_ == SimilarityKernel::kInt8
               ? static_cast<int>(RoundUp(rows2, kColumnsPerStep))
               : rows2;
  }

  void Compute(const Eigen::Index i0, const int rows1, const Eigen::Index j0,
               const int rows2, float* tile) const {
    if (first_.kernel_ == SimilarityKernel::kInt8) {
      ComputeInt8(i0, rows1, j0, rows2, tile);
      AddHighEntries(i0, rows1, j0, rows2, tile);
    } else {
      ComputeFloat(i0, rows1, j0, rows2, tile);
    }
  }

 private:
  // Column-major (second rows x first rows) = the tile, row-major.
  void ComputeFloat(const Eigen::Index i0, const int rows1, const Eigen::Index j0,
                    const int rows2, float* tile) const {
    const int dim = first_.dim_;
    const char trans_a = 'T', trans_b = 'N';
    const float alpha = 1, beta = 0;
    sgemm_(&trans_a, &trans_b, &rows2, &rows1, &dim, &alpha,
           second_.floats_.data() + j0 * dim, &dim,
           first_.floats_.data() + i0 * dim, &dim, &beta, tile, &rows2);
  }

  // 4 first-image rows x 64 second-image rows per step: 16 accumulators of
  // 16 int32 lanes; each vpdpbusd adds 4 byte products per lane. (GCC 12
  // warns, wrongly, about the _mm512_undefined_ps inside _mm512_cvtepi32_ps.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
  __attribute__((target("avx512f,avx512bw,avx512vnni")))
  void ComputeInt8(const Eigen::Index i0, const int rows1, const Eigen::Index j0,
                   const int rows2, float* tile) const {
    const int dim = first_.dim_;
    const int stride = Stride(rows2);
    for (int i = 0; i < rows1; i += kRowsPerStep) {
      const uint8_t* a = first_.bytes_.data() + (i0 + i) * dim;
      for (int j = 0; j < stride; j += kColumnsPerStep) {
        const int8_t* b = second_.packed_.data() + (j0 + j) * dim;
        __m512i acc[kRowsPerStep][4];
        for (auto& row : acc) {
          for (auto& lane : row) lane = _mm512_setzero_si512();
        }
        for (int k = 0; k < dim; k += 4) {
          __m512i bv[4];
          for (int c = 0; c < 4; ++c) {
            bv[c] = _mm512_loadu_si512(b + c * kBlockRows * dim + k * kBlockRows);
          }
          for (int r = 0; r < kRowsPerStep; ++r) {
            int32_t four;
            std::memcpy(&four, a + r * dim + k, sizeof(four));
            const __m512i av = _mm512_set1_epi32(four);
            for (int c = 0; c < 4; ++c) acc[r][c] = _mm512_dpbusd_epi32(acc[r][c], av, bv[c]);
          }
        }
        for (int r = 0; r < kRowsPerStep && i + r < rows1; ++r) {
          float* out = tile + static_cast<Eigen::Index>(i + r) * stride + j;
          for (int c = 0; c < 4; ++c) {
            _mm512_storeu_ps(out + c * kBlockRows, _mm512_cvtepi32_ps(acc[r][c]));
          }
        }
      }
    }
  }

#pragma GCC diagnostic pop

  // The entries >= 128 of the second image beyond the 127 the kernel used.
  void AddHighEntries(const Eigen::Index i0, const int rows1, const Eigen::Index j0,
                      const int rows2, float* tile) const {
    const int dim = first_.dim_;
    const int stride = Stride(rows2);
    const auto& high = second_.high_;
    auto it = std::lower_bound(high.begin(), high.end(), j0,
                               [](const auto& row, const Eigen::Index j) { return row.first < j; });
    for (; it != high.end() && it->first < j0 + rows2; ++it) {
      for (int i = 0; i < rows1; ++i) {
        const uint8_t* a = first_.bytes_.data() + (i0 + i) * dim;
        int extra = 0;
        for (const auto& [k, v] : it->second) extra += a[k] * v;
        tile[static_cast<Eigen::Index>(i) * stride + (it->first - j0)] +=
            static_cast<float>(extra);
      }
    }
  }

  const MatchableDescriptors& first_;
  const MatchableDescriptors& second_;
};

std::vector<std::pair<int, int>> MatchDescriptorsExact(
    const DescriptorMatchingOptions& options,
    const MatchableDescriptors& descriptors1,
    const MatchableDescriptors& descriptors2) {
  CHECK(options.Check());
  if (descriptors1.Dim() != descriptors2.Dim() ||
      descriptors1.Kernel() != descriptors2.Kernel()) {
    throw std::invalid_argument(
        "descriptors of " + std::to_string(descriptors1.Dim()) + " and " +
        std::to_string(descriptors2.Dim()) +
        " dimensions, or prepared for different kernels, cannot be matched");
  }
  const Eigen::Index n1 = descriptors1.NumRows(), n2 = descriptors2.NumRows();
  std::vector<std::pair<int, int>> matches;
  if (n1 == 0 || n2 == 0 || descriptors1.Dim() == 0) return matches;

  TopTwo rows(n1), columns(n2);
  if (!options.cross_check) columns.second.assign(n2, INFINITY);
  const bool int8 = descriptors1.Kernel() == SimilarityKernel::kInt8;
  const Eigen::Index tile1 = int8 ? RoundUp(options.tile_rows1, kRowsPerStep)
                                  : options.tile_rows1;
  const Eigen::Index tile2 = int8 ? RoundUp(options.tile_rows2, kColumnsPerStep)
                                  : options.tile_rows2;
  const TileComputer computer(descriptors1, descriptors2);
  std::vector<float> tile(static_cast<size_t>(
      std::min(tile1, n1) * computer.Stride(static_cast<int>(std::min(tile2, n2)))));
  // Row tiles in order, and within each the column tiles in order: every row
  // sees its columns, and every column its rows, by increasing index.
  for (Eigen::Index i0 = 0; i0 < n1; i0 += tile1) {
    const int rows1 = static_cast<int>(std::min(tile1, n1 - i0));
    for (Eigen::Index j0 = 0; j0 < n2; j0 += tile2) {
      const int rows2 = static_cast<int>(std::min(tile2, n2 - j0));
      computer.Compute(i0, rows1, j0, rows2, tile.data());
      ScanTile(tile.data(), computer.Stride(rows2), i0, rows1, j0, rows2,
               options.cross_check, &rows, &columns);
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
