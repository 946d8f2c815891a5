#include "retrieval/descriptor_matching.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <iostream>

#include "feature/sift.h"

namespace colmap_ext {
namespace retrieval {
namespace {

using Uint8Matrix = colmap::FeatureDescriptors;

// SIFT-like descriptors: non-negative, L2 norm ~512, entries <= 255.
Uint8Matrix RandomDescriptors(const int n, std::mt19937* rng) {
  std::gamma_distribution<float> entry(0.5f, 1.0f);
  Uint8Matrix descriptors(n, 128);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXf v(128);
    for (int k = 0; k < 128; ++k) v(k) = entry(*rng);
    v *= 512.0f / v.norm();
    for (int k = 0; k < 128; ++k) {
      descriptors(i, k) = static_cast<uint8_t>(std::min(255.0f, std::round(v(k))));
    }
  }
  return descriptors;
}

// A second view: `num_shared` rows of `first` in a shuffled order with noise
// of +-`noise` per entry, then `num_new` unrelated rows.
Uint8Matrix SecondView(const Uint8Matrix& first, const int num_shared,
                       const int num_new, const int noise, std::mt19937* rng) {
  std::vector<int> order(first.rows());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), *rng);
  std::uniform_int_distribution<int> jitter(-noise, noise);
  Uint8Matrix second(num_shared + num_new, 128);
  for (int i = 0; i < num_shared; ++i) {
    for (int k = 0; k < 128; ++k) {
      second(i, k) = static_cast<uint8_t>(
          std::clamp(first(order[i], k) + jitter(*rng), 0, 255));
    }
  }
  second.bottomRows(num_new) = RandomDescriptors(num_new, rng);
  return second;
}

colmap::FeatureMatches Reference(const DescriptorMatchingOptions& options,
                                 const Uint8Matrix& d1, const Uint8Matrix& d2) {
  colmap::SiftMatchingOptions colmap_options;
  colmap_options.max_ratio = options.max_ratio;
  colmap_options.max_distance = options.max_distance;
  colmap_options.cross_check = options.cross_check;
  colmap::FeatureMatches matches;
  colmap::MatchSiftFeaturesCPUBruteForce(colmap_options, d1, d2, &matches);
  return matches;
}

// Ours with the kernel of the test (see DescriptorMatchingTest).
SimilarityKernel kernel = SimilarityKernel::kFloat;

std::vector<std::pair<int, int>> Ours(const DescriptorMatchingOptions& options,
                                      const Uint8Matrix& d1,
                                      const Uint8Matrix& d2) {
  return MatchDescriptorsExact(options, MatchableDescriptors(d1, kernel),
                               MatchableDescriptors(d2, kernel));
}

void ExpectSameMatches(const DescriptorMatchingOptions& options,
                       const Uint8Matrix& d1, const Uint8Matrix& d2) {
  const colmap::FeatureMatches reference = Reference(options, d1, d2);
  const auto ours = Ours(options, d1, d2);
  ASSERT_EQ(ours.size(), reference.size());
  for (size_t k = 0; k < ours.size(); ++k) {
    EXPECT_EQ(ours[k].first, static_cast<int>(reference[k].point2D_idx1));
    EXPECT_EQ(ours[k].second, static_cast<int>(reference[k].point2D_idx2));
  }
}

// Every test with both kernels: int8 (where this CPU has AVX-512 VNNI; else
// it falls back to float, and the int8 cases say so) and float.
class DescriptorMatchingTest : public ::testing::TestWithParam<SimilarityKernel> {
 protected:
  void SetUp() override {
    kernel = GetParam();
    if (kernel == SimilarityKernel::kInt8 && !Int8KernelAvailable()) {
      std::cout << "note: no AVX-512 VNNI here; the int8 cases run the float kernel"
                << std::endl;
    }
  }
  std::mt19937 rng_{7};
};

TEST_P(DescriptorMatchingTest, EqualsColmapBruteForceOverTileShapes) {
  const Uint8Matrix d1 = RandomDescriptors(300, &rng_);
  const Uint8Matrix d2 = SecondView(d1, 200, 150, 12, &rng_);
  const auto reference = Reference(DescriptorMatchingOptions(), d1, d2);
  ASSERT_GT(reference.size(), 100u);  // the case is not trivial
  for (const auto& [t1, t2] : {std::pair{256, 1024}, {7, 5}, {1, 350}, {300, 1},
                              {64, 33}}) {
    SCOPED_TRACE(std::to_string(t1) + " x " + std::to_string(t2));
    DescriptorMatchingOptions options;
    options.tile_rows1 = t1;
    options.tile_rows2 = t2;
    ExpectSameMatches(options, d1, d2);
  }
}

// Each SiftMatching option that decides a match changes the result here, and
// ours follows COLMAP's in every setting.
TEST_P(DescriptorMatchingTest, HonoursRatioDistanceAndCrossCheck) {
  const Uint8Matrix d1 = RandomDescriptors(250, &rng_);
  const Uint8Matrix d2 = SecondView(d1, 180, 120, 30, &rng_);
  const DescriptorMatchingOptions defaults;
  const size_t num_default = Ours(defaults, d1, d2).size();
  for (const float ratio : {0.6f, 0.8f, 0.95f, 1.0f, 1.5f}) {
    DescriptorMatchingOptions options;
    options.max_ratio = ratio;
    SCOPED_TRACE(ratio);
    ExpectSameMatches(options, d1, d2);
    if (ratio == 0.6f) {
      EXPECT_LT(Ours(options, d1, d2).size(), num_default);
    }
  }
  for (const float distance : {0.2f, 0.4f, 0.7f, 2.0f}) {
    DescriptorMatchingOptions options;
    options.max_distance = distance;
    SCOPED_TRACE(distance);
    ExpectSameMatches(options, d1, d2);
    if (distance == 0.2f) {
      EXPECT_LT(Ours(options, d1, d2).size(), num_default);
    }
  }
}

// Two near-identical rows of the first image both find the same row of the
// second one way; that row cannot tell them apart, so the mutual check drops
// both.
TEST_P(DescriptorMatchingTest, CrossCheckDropsOneWayMatches) {
  const Uint8Matrix base = RandomDescriptors(60, &rng_);
  Uint8Matrix d1(120, 128);
  d1 << base, SecondView(base, 60, 0, 2, &rng_);
  const Uint8Matrix d2 = SecondView(base, 60, 40, 3, &rng_);
  DescriptorMatchingOptions one_way;
  one_way.cross_check = false;
  ExpectSameMatches(one_way, d1, d2);
  const DescriptorMatchingOptions mutual;
  ExpectSameMatches(mutual, d1, d2);
  EXPECT_GT(Ours(one_way, d1, d2).size(), Ours(mutual, d1, d2).size() + 50);
}

// Equal similarities: a duplicated row of the second image is the best and
// the second best at once, which the ratio test refuses (as COLMAP's >=);
// with a ratio above 1 the first of the two is taken, as in COLMAP's.
TEST_P(DescriptorMatchingTest, TiesResolveAsColmap) {
  const Uint8Matrix d1 = RandomDescriptors(40, &rng_);
  Uint8Matrix d2 = SecondView(d1, 40, 0, 0, &rng_);
  Uint8Matrix doubled(80, 128);
  doubled << d2, d2;
  for (const float ratio : {0.8f, 1.2f}) {
    DescriptorMatchingOptions options;
    options.max_ratio = ratio;
    options.cross_check = false;
    SCOPED_TRACE(ratio);
    ExpectSameMatches(options, d1, doubled);
    const auto ours = Ours(options, d1, doubled);
    if (ratio < 1) {
      EXPECT_TRUE(ours.empty());
    } else {
      EXPECT_FALSE(ours.empty());
    }
    for (const auto& m : ours) EXPECT_LT(m.second, 40);
  }
}

TEST_P(DescriptorMatchingTest, EmptyAndMismatchedInputs) {
  const Uint8Matrix d1 = RandomDescriptors(10, &rng_);
  const Uint8Matrix none(0, 128);
  EXPECT_TRUE(Ours(DescriptorMatchingOptions(), d1, none).empty());
  EXPECT_TRUE(Ours(DescriptorMatchingOptions(), none, d1).empty());
  // A zero similarity is never a match, as in COLMAP (all-zero descriptors).
  const Uint8Matrix zeros = Uint8Matrix::Zero(5, 128);
  ExpectSameMatches(DescriptorMatchingOptions(), zeros, d1);
  EXPECT_TRUE(Ours(DescriptorMatchingOptions(), zeros, d1).empty());
  const Uint8Matrix short_rows = Uint8Matrix::Ones(3, 64);
  EXPECT_THROW(MatchDescriptorsExact(DescriptorMatchingOptions(),
                                     MatchableDescriptors(d1, kernel),
                                     MatchableDescriptors(short_rows, kernel)),
               std::invalid_argument);
  if (Int8KernelAvailable()) {
    EXPECT_THROW(MatchDescriptorsExact(
                     DescriptorMatchingOptions(),
                     MatchableDescriptors(d1, SimilarityKernel::kInt8),
                     MatchableDescriptors(d1, SimilarityKernel::kFloat)),
                 std::invalid_argument);
  }
}

// Entries of 128 and above (the int8 kernel's remainder path): rows with
// large entries in either image, matched against rows without.
TEST_P(DescriptorMatchingTest, LargeEntriesAreExact) {
  Uint8Matrix d1 = RandomDescriptors(200, &rng_);
  for (int i = 0; i < 200; i += 3) {
    d1(i, i % 128) = 255;
    d1(i, (i * 7) % 128) = 200;
  }
  Uint8Matrix d2 = SecondView(d1, 150, 90, 8, &rng_);
  for (int j = 0; j < d2.rows(); j += 5) d2(j, (j * 11) % 128) = 250;
  ExpectSameMatches(DescriptorMatchingOptions(), d1, d2);
  ExpectSameMatches(DescriptorMatchingOptions(), d2, d1);
  DescriptorMatchingOptions small_tiles;
  small_tiles.tile_rows1 = 5;
  small_tiles.tile_rows2 = 70;
  ExpectSameMatches(small_tiles, d1, d2);
  EXPECT_GT(Ours(DescriptorMatchingOptions(), d1, d2).size(), 100u);
}

INSTANTIATE_TEST_SUITE_P(Kernels, DescriptorMatchingTest,
                         ::testing::Values(SimilarityKernel::kInt8,
                                           SimilarityKernel::kFloat),
                         [](const auto& info) {
                           return info.param == SimilarityKernel::kInt8 ? "int8"
                                                                        : "float";
                         });

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
