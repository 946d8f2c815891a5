#include "retrieval/pair_pretest.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

namespace colmap_ext {
namespace retrieval {
namespace {

// A random SIFT-like descriptor as COLMAP stores it: a random direction of
// the positive orthant, L2 norm 512, entries 0..255.
void RandomDescriptor(std::mt19937* rng, colmap::FeatureDescriptors* d, int row) {
  std::normal_distribution<float> normal(0.f, 1.f);
  Eigen::VectorXf v(d->cols());
  for (int c = 0; c < v.size(); ++c) v[c] = std::abs(normal(*rng));
  v = (v * (512.f / v.norm())).cwiseMin(255.f);
  for (int c = 0; c < v.size(); ++c) (*d)(row, c) = static_cast<uint8_t>(v[c]);
}

struct Image {
  colmap::FeatureKeypoints keypoints;
  colmap::FeatureDescriptors descriptors;
};

// `n` features at random places of a 1000 x 800 image, of scale 1 + index.
Image RandomImage(std::mt19937* rng, int n) {
  std::uniform_real_distribution<float> x(0.f, 1000.f), y(0.f, 800.f);
  Image image;
  image.descriptors.resize(n, 128);
  for (int i = 0; i < n; ++i) {
    image.keypoints.emplace_back(x(*rng), y(*rng), 1.f + i, 0.f);
    RandomDescriptor(rng, &image.descriptors, i);
  }
  return image;
}

// The first `shared` features of `image` seen again through a homography
// (a shift and slight rotation), the rest new; scales kept.
Image SeenAgain(const Image& image, int shared, std::mt19937* rng) {
  Image other = RandomImage(rng, static_cast<int>(image.keypoints.size()));
  const double c = std::cos(0.1), s = std::sin(0.1);
  for (int i = 0; i < shared; ++i) {
    const auto& k = image.keypoints[i];
    other.keypoints[i] = colmap::FeatureKeypoint(
        static_cast<float>(c * k.x - s * k.y + 40), static_cast<float>(s * k.x + c * k.y - 25),
        k.ComputeScale(), 0.f);
    other.descriptors.row(i) = image.descriptors.row(i);
  }
  return other;
}

PretestFeatures Select(const Image& image, int num_features) {
  return SelectPretestFeatures(image.keypoints, image.descriptors, num_features);
}

TEST(SelectPretestFeatures, KeepsTheLargestScales) {
  std::mt19937 rng(1);
  const Image image = RandomImage(&rng, 50);  // scale 1 + index
  const PretestFeatures top = Select(image, 10);
  ASSERT_EQ(top.points.size(), 10u);
  EXPECT_EQ(top.descriptors.NumRows(), 10);
  // The keypoints 40-49.
  std::set<std::pair<double, double>> chosen, largest;
  for (const Eigen::Vector2d& p : top.points) chosen.emplace(p.x(), p.y());
  for (int i = 40; i < 50; ++i) {
    largest.emplace(image.keypoints[i].x, image.keypoints[i].y);
  }
  EXPECT_EQ(chosen, largest);
  EXPECT_EQ(Select(image, 200).points.size(), 50u);
}

TEST(PretestInliers, SharedGroundPassesAndUnrelatedImagesDoNot) {
  std::mt19937 rng(2);
  const Image a = RandomImage(&rng, 300);
  const Image b = SeenAgain(a, 0, &rng);
  DescriptorMatchingOptions matching;
  PretestOptions options;
  options.num_features = 300;
  // The largest-scale features are the last ones: share those.
  Image shared = a;
  std::reverse(shared.keypoints.begin(), shared.keypoints.end());
  shared.descriptors = shared.descriptors.colwise().reverse().eval();
  const Image c = SeenAgain(shared, 40, &rng);
  const int seen = PretestInliers(matching, options, Select(shared, 300), Select(c, 300), 7);
  EXPECT_GE(seen, 36);
  EXPECT_LE(seen, 40);
  EXPECT_LT(PretestInliers(matching, options, Select(a, 300), Select(b, 300), 7),
            options.min_num_inliers);
  // The same seed, the same count.
  EXPECT_EQ(PretestInliers(matching, options, Select(shared, 300), Select(c, 300), 7),
            seen);
}

TEST(PretestInliers, OnlyTheTopFeaturesAreLookedAt) {
  std::mt19937 rng(3);
  // Scale grows with the index: share the 20 smallest-scale features only.
  const Image a = RandomImage(&rng, 200);
  const Image b = SeenAgain(a, 20, &rng);
  DescriptorMatchingOptions matching;
  PretestOptions options;
  options.num_features = 200;
  EXPECT_GE(PretestInliers(matching, options, Select(a, 200), Select(b, 200), 1), 18);
  options.num_features = 100;
  EXPECT_LT(PretestInliers(matching, options, Select(a, 100), Select(b, 100), 1), 4);
}

TEST(PretestOptions, Check) {
  PretestOptions options;
  EXPECT_TRUE(options.Check());
  options.min_num_inliers = 3;
  EXPECT_FALSE(options.Check());
  options = PretestOptions();
  options.num_features = 0;
  EXPECT_FALSE(options.Check());
  options = PretestOptions();
  options.max_error = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
