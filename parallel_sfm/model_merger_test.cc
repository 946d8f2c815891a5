#include "parallel_sfm/model_merger.h"

#include <gtest/gtest.h>

#include "parallel_sfm/synthetic_scene_test_util.h"

namespace colmap_ext {
namespace parallel_sfm {
namespace {

using testing::SyntheticScene;

// A similarity: scale 2.5, rotation about (1, 2, 3), translation.
Eigen::Matrix3x4d SomeSim3() {
  Eigen::Matrix3x4d m;
  m.block<3, 3>(0, 0) =
      2.5 * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  m.col(3) = Eigen::Vector3d(10, -4, 7);
  return m;
}

TEST(ModelMerger, Sim3FromCommonPointsRecoversTheTransform) {
  const SyntheticScene scene(2, 6, 3000, 1);
  const std::set<int> left = {0, 1, 2, 3, 6, 7, 8, 9};
  const std::set<int> right = {2, 3, 4, 5, 8, 9, 10, 11};
  const colmap::Reconstruction a = scene.Model(left);
  const colmap::Reconstruction b = scene.Model(right, SomeSim3());
  EXPECT_GT(FindCommonPoints(a, b).size(), 100u);
  const Sim3Estimate sim3 = EstimateSim3(a, b, MergeOptions());
  ASSERT_TRUE(sim3.success);
  EXPECT_EQ(sim3.num_inliers, sim3.num_common);
  EXPECT_LT(sim3.relative_rms, 1e-6);
  // b_to_a undoes SomeSim3.
  const Eigen::Vector3d x(3, 5, 1);
  const Eigen::Vector3d y = SomeSim3() * x.homogeneous();
  EXPECT_LT((sim3.b_to_a * y.homogeneous() - x).norm(), 1e-6);
}

TEST(ModelMerger, MergesIntoOneModelWithAllTracks) {
  const SyntheticScene scene(2, 6, 3000, 2);
  const std::set<int> left = {0, 1, 2, 3, 6, 7, 8, 9};
  const std::set<int> right = {2, 3, 4, 5, 8, 9, 10, 11};
  std::vector<colmap::Reconstruction> models;
  models.push_back(scene.Model(left));
  models.push_back(scene.Model(right, SomeSim3()));
  ModelMerger merger{MergeOptions()};
  const auto merged = merger.Merge(std::move(models));
  ASSERT_EQ(merged.size(), 1u);
  ASSERT_EQ(merger.Log().size(), 1u);
  EXPECT_TRUE(merger.Log()[0].success);
  EXPECT_EQ(merged[0].NumRegImages(), 12u);
  std::set<int> all = left;
  all.insert(right.begin(), right.end());
  // Every world point seen twice is one track, none duplicated or lost,
  // except those seen exactly once on each side (no shared observation).
  const size_t expected = scene.NumPointsSeenTwice(all);
  EXPECT_LE(merged[0].NumPoints3D(), expected);
  EXPECT_GE(merged[0].NumPoints3D(), expected * 95 / 100);
  EXPECT_LT(merged[0].ComputeMeanReprojectionError(), 1e-6);
}

TEST(ModelMerger, DisjointModelsStaySeparate) {
  const SyntheticScene scene(1, 8, 2000, 3);
  std::vector<colmap::Reconstruction> models;
  models.push_back(scene.Model({0, 1, 2}));
  models.push_back(scene.Model({5, 6, 7}, SomeSim3()));
  ModelMerger merger{MergeOptions()};
  const auto merged = merger.Merge(std::move(models));
  EXPECT_EQ(merged.size(), 2u);
  EXPECT_TRUE(merger.Log().empty());  // no common points: no candidate
}

TEST(ModelMerger, TooFewCommonPointsIsNotForced) {
  const SyntheticScene scene(1, 6, 600, 4);
  std::vector<colmap::Reconstruction> models;
  models.push_back(scene.Model({0, 1, 2}));
  models.push_back(scene.Model({2, 3, 4}, SomeSim3()));
  MergeOptions options;
  options.min_common_points = 100000;
  ModelMerger merger(options);
  const auto merged = merger.Merge(std::move(models));
  EXPECT_EQ(merged.size(), 2u);
  ASSERT_EQ(merger.Log().size(), 1u);
  EXPECT_FALSE(merger.Log()[0].success);
  EXPECT_EQ(merger.Log()[0].reason, "too few common points");
}

TEST(MergeOptions, Check) {
  MergeOptions options;
  EXPECT_TRUE(options.Check());
  options.min_common_points = 2;
  EXPECT_FALSE(options.Check());
  options = MergeOptions();
  options.min_inlier_ratio = 0;
  EXPECT_FALSE(options.Check());
  options = MergeOptions();
  options.max_relative_error = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
