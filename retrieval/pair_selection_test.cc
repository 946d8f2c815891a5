#include "retrieval/pair_selection.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

std::vector<Neighbor> FromDistances(const std::vector<float>& d) {
  std::vector<Neighbor> n;
  for (size_t i = 0; i < d.size(); ++i) n.push_back({static_cast<int>(i), d[i]});
  return n;
}

TEST(PairSelection, InverseLinearNormalization) {
  const auto s = DistancesToSimilarities(FromDistances({1, 2, 3, 5}));
  ASSERT_EQ(s.size(), 4u);
  EXPECT_DOUBLE_EQ(s[0], 1.0);
  EXPECT_DOUBLE_EQ(s[1], 0.75);
  EXPECT_DOUBLE_EQ(s[2], 0.5);
  EXPECT_DOUBLE_EQ(s[3], 0.0);
  const auto flat = DistancesToSimilarities(FromDistances({2, 2, 2}));
  for (double v : flat) EXPECT_DOUBLE_EQ(v, 1.0);
}

TEST(PairSelection, FitPowerLawRecoversExactCurve) {
  std::vector<double> y;
  for (int x = 1; x <= 100; ++x) y.push_back(0.9 * std::pow(x, -0.7));
  const PowerLaw fit = FitPowerLaw(y);
  EXPECT_NEAR(fit.a, 0.9, 1e-9);
  EXPECT_NEAR(fit.b, -0.7, 1e-9);
}

// A power-law head of true overlaps followed by a flat, noisy tail of
// unrelated images, as in the paper's Fig. 3.
std::vector<double> HeadAndTail(int head, int tail, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(0.0, 0.08);
  std::vector<double> s;
  for (int x = 1; x <= head; ++x) s.push_back(std::pow(x, -0.35));
  for (int x = 0; x < tail; ++x) s.push_back(0.12 + noise(rng));
  std::sort(s.rbegin(), s.rend());
  return s;
}

TEST(PairSelection, AdaptiveKeepsTheHeadAndDropsTheTail) {
  for (unsigned seed = 0; seed < 10; ++seed) {
    const auto scores = HeadAndTail(20, 280, seed);
    const int cutoff = AdaptiveCutoff(scores, 1.0);
    EXPECT_GE(cutoff, 10) << seed;
    EXPECT_LE(cutoff, 20) << seed;
  }
}

TEST(PairSelection, AdaptiveFollowsTheHeadLength) {
  const int short_head = AdaptiveCutoff(HeadAndTail(8, 292, 1), 1.0);
  const int long_head = AdaptiveCutoff(HeadAndTail(40, 260, 1), 1.0);
  EXPECT_LT(short_head, long_head);
  EXPECT_LE(short_head, 8);
}

TEST(PairSelection, AFlatFitKeepsEveryNeighbour) {
  // Two or three images: one or two neighbours, nothing to separate.
  EXPECT_EQ(AdaptiveCutoff({1.0}, 1.0), 1);
  EXPECT_EQ(AdaptiveCutoff({1.0, 0.0}, 1.0), 2);
  EXPECT_EQ(AdaptiveCutoff({}, 1.0), 0);
}

TEST(PairSelection, LargerMultiplierKeepsFewer) {
  const auto scores = HeadAndTail(30, 270, 3);
  EXPECT_GE(AdaptiveCutoff(scores, 0.5), AdaptiveCutoff(scores, 1.0));
  EXPECT_GE(AdaptiveCutoff(scores, 1.0), AdaptiveCutoff(scores, 2.0));
}

TEST(PairSelection, NumPairsToKeepModes) {
  std::vector<float> d;
  for (int i = 0; i < 50; ++i) d.push_back(1.0f + i);
  const auto neighbors = FromDistances(d);
  PairSelectionOptions options;
  options.mode = SelectionMode::kFixed;
  options.fixed_num_neighbors = 30;
  EXPECT_EQ(NumPairsToKeep(options, neighbors), 30);
  options.fixed_num_neighbors = 80;
  options.num_neighbors = 100;
  EXPECT_EQ(NumPairsToKeep(options, neighbors), 50);
  options.mode = SelectionMode::kAdaptive;
  options.min_num_pairs = 45;
  EXPECT_GE(NumPairsToKeep(options, neighbors), 45);
  EXPECT_EQ(NumPairsToKeep(options, {}), 0);
}

TEST(PairSelectionOptions, Check) {
  PairSelectionOptions options;
  EXPECT_TRUE(options.Check());
  options.std_multiplier = -1;
  EXPECT_FALSE(options.Check());
  options = PairSelectionOptions();
  options.num_neighbors = 0;
  EXPECT_FALSE(options.Check());
  options = PairSelectionOptions();
  options.fixed_num_neighbors = 301;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
