#include "retrieval/footprint.h"

#include <cmath>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

// Strips along x: `columns` stations `dx` m apart, `rows` strips `dy` apart.
std::vector<PositionPrior> Grid(int columns, int rows, double dx, double dy) {
  std::vector<PositionPrior> priors;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      priors.emplace_back(Eigen::Vector3d(c * dx, r * dy, 50));
    }
  }
  return priors;
}

// The inliers of two nadir images whose rectangular footprints reach
// `along` x `across` metres, `peak` at no offset.
int RectangleInliers(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                     double along, double across, double peak) {
  const double overlap = std::max(0.0, 1 - std::abs(a.x() - b.x()) / along) *
                         std::max(0.0, 1 - std::abs(a.y() - b.y()) / across);
  return static_cast<int>(std::lround(peak * overlap));
}

// Every pair of the grid within `radius` metres, with its rectangle inliers.
std::vector<IndexedInliers> VerifiedWithin(const std::vector<PositionPrior>& priors,
                                           double radius, double along,
                                           double across) {
  std::vector<IndexedInliers> verified;
  for (size_t i = 0; i < priors.size(); ++i) {
    for (size_t j = i + 1; j < priors.size(); ++j) {
      const Eigen::Vector2d a = priors[i]->head<2>();
      const Eigen::Vector2d b = priors[j]->head<2>();
      if ((a - b).norm() > radius) continue;
      verified.push_back({static_cast<int>(i), static_cast<int>(j),
                          RectangleInliers(a, b, along, across, 2000)});
    }
  }
  return verified;
}

std::vector<FootprintSample> ModelSamples(double s0, double along, double across) {
  std::vector<FootprintSample> samples;
  int image = 0;
  for (double a = 0; a <= 2; a += 0.5) {
    for (double c = 0; c <= 2; c += 0.5) {
      if (a == 0 && c == 0) continue;
      samples.push_back({image++ % 7, a, c, s0 * (1 - a / along) * (1 - c / across)});
    }
  }
  return samples;
}

TEST(FitFootprint, RecoversTheRectangleOfExactSamples) {
  const auto footprint = FitFootprint(ModelSamples(0.9, 3, 5), FootprintOptions());
  ASSERT_TRUE(footprint.has_value());
  EXPECT_NEAR(footprint->along, 3, 1e-4);
  EXPECT_NEAR(footprint->across, 5, 1e-4);
  EXPECT_EQ(footprint->num_samples, 24);
  EXPECT_EQ(footprint->num_images, 7);
}

TEST(FitFootprint, TooFewSamplesOrImagesGiveNone) {
  FootprintOptions options;
  const auto samples = ModelSamples(1, 3, 5);  // 24 samples, 7 images
  options.min_samples = 25;
  EXPECT_FALSE(FitFootprint(samples, options).has_value());
  options.min_samples = 20;
  options.min_images = 8;
  EXPECT_FALSE(FitFootprint(samples, options).has_value());
  options.min_images = 7;
  EXPECT_TRUE(FitFootprint(samples, options).has_value());
}

TEST(FitFootprint, ACorridorWithNothingAcrossGetsAtLeastItsReachAlong) {
  std::vector<FootprintSample> samples;
  for (int k = 0; k < 30; ++k) {
    const double a = 0.25 + 0.25 * (k % 8);
    samples.push_back({k % 10, a, 0.0, 1 - a / 4});
  }
  const auto footprint = FitFootprint(samples, FootprintOptions());
  ASSERT_TRUE(footprint.has_value());
  EXPECT_NEAR(footprint->along, 4, 1e-4);
  EXPECT_GE(footprint->across, footprint->along);
}

TEST(FitFootprint, SharesThatDoNotFallWithDistanceGiveNone) {
  std::vector<FootprintSample> samples;
  for (int k = 0; k < 30; ++k) samples.push_back({k % 10, 0.1 * k, 0.05 * k, 1.0});
  // Flat: the fit runs to the largest reach allowed, which is no footprint.
  EXPECT_FALSE(FitFootprint(samples, FootprintOptions()).has_value());
}

TEST(FitFootprint, SamplesAllVeryNearStartInsideTheBoundsAndGiveNone) {
  std::vector<FootprintSample> samples;
  for (int k = 0; k < 30; ++k) {
    samples.push_back({k % 10, 0.01 * (k % 3 + 1), 0.0, 1 - 0.1 * (k % 3)});
  }
  // The fit is asked for a reach below half a spacing: none, not a failure.
  EXPECT_FALSE(FitFootprint(samples, FootprintOptions()).has_value());
}

TEST(FootprintSamples, OffsetsInLocalSpacingsAndSharesOfEachImagesBest) {
  const auto priors = Grid(3, 1, 10, 0);  // three stations 10 m apart
  const PriorGate gate(PriorOptions(), priors);
  ASSERT_TRUE(gate.Active());
  ASSERT_DOUBLE_EQ(gate.Spacing(0), 20);  // the second nearest: 20 m
  const auto samples = FootprintSamples(gate, {{0, 1, 100}, {0, 2, 50}});
  ASSERT_EQ(samples.size(), 4u);
  // From image 0: 1 at half a spacing (its best), 2 at one spacing.
  EXPECT_EQ(samples[0].image, 0);
  EXPECT_DOUBLE_EQ(samples[0].along, 0.5);
  EXPECT_NEAR(samples[0].across, 0, 1e-12);
  EXPECT_DOUBLE_EQ(samples[0].share, 1);
  EXPECT_EQ(samples[1].image, 1);
  EXPECT_DOUBLE_EQ(samples[1].share, 1);
  EXPECT_EQ(samples[3].image, 2);
  EXPECT_DOUBLE_EQ(samples[2].share, 0.5);  // 0 -> 2, of 0's best 100
  EXPECT_DOUBLE_EQ(samples[3].share, 1);    // 2 -> 0, 2's only pair
}

TEST(FootprintSamples, ImagesWithoutAPriorOrOnARigGiveNone) {
  auto priors = Grid(6, 2, 10, 20);
  priors[0].reset();                    // no prior
  priors[7] = priors[6];                // 6 and 7: one rig position
  const PriorGate gate(PriorOptions(), priors);
  const auto samples = FootprintSamples(gate, {{0, 1, 100}, {6, 7, 80}, {1, 2, 90}});
  ASSERT_EQ(samples.size(), 2u);  // only 1 - 2, from both ends
  EXPECT_EQ(samples[0].image, 1);
  EXPECT_EQ(samples[1].image, 2);
}

TEST(LearnedGate, TheFirstRoundOfAGridTeachesItsRectangle) {
  // 12 stations 10 m apart on 5 strips 25 m apart; footprints 45 m along
  // the strips and 90 m across: 4.5 x 9 spacings of 10 m.
  const auto priors = Grid(12, 5, 10, 25);
  PriorOptions core;
  core.gate_spacings = 2;
  const PriorGate gate(core, priors);
  ASSERT_DOUBLE_EQ(gate.Spacing(30), 10);
  // The first round: every pair within 2 spacings (30 m) of each other.
  const auto samples = FootprintSamples(gate, VerifiedWithin(priors, 30, 45, 90));
  const auto footprint = FitFootprint(samples, FootprintOptions());
  ASSERT_TRUE(footprint.has_value());
  // Inliers are rounded to whole numbers: the fit is near, not exact.
  EXPECT_NEAR(footprint->along, 4.5, 0.05);
  EXPECT_NEAR(footprint->across, 9, 0.2);
  EXPECT_EQ(footprint->num_images, 60);
  const PriorOptions learned = LearnedGate(core, *footprint, FootprintOptions());
  EXPECT_NEAR(learned.gate_spacings, 1.1 * 4.5, 0.05 + 1e-9);  // reach_margin
  EXPECT_NEAR(learned.across_scale, 2, 0.05 + 1e-9);
  EXPECT_EQ(learned.min_pairs, core.min_pairs);  // the rest is kept
}

TEST(LearnedGate, RoundsToTwentiethsAndNeverNarrowsAcross) {
  Footprint footprint;
  footprint.along = 2.4;
  footprint.across = 3.7;
  FootprintOptions options;
  const PriorOptions learned = LearnedGate(PriorOptions(), footprint, options);
  EXPECT_NEAR(learned.gate_spacings, 2.65, 1e-9);  // 1.1 x 2.4 = 2.64
  EXPECT_NEAR(learned.across_scale, 1.55, 1e-9);   // 3.7 / 2.4 = 1.54
  footprint.across = 2.0;
  EXPECT_DOUBLE_EQ(LearnedGate(PriorOptions(), footprint, options).across_scale, 1);
}

TEST(FootprintOptions, Check) {
  FootprintOptions options;
  EXPECT_TRUE(options.Check());
  options.core_spacings = 0;
  EXPECT_FALSE(options.Check());
  options = FootprintOptions();
  options.reach_margin = 0.9;
  EXPECT_FALSE(options.Check());
  options = FootprintOptions();
  options.min_samples = 0;
  EXPECT_FALSE(options.Check());
  options = FootprintOptions();
  options.min_images = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
