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

// Two rows of 6 images: a holds the left 4 columns, b (in another frame)
// the right 4; the middle two columns (images 2, 3, 8, 9) are in both.
const std::set<int> kLeft = {0, 1, 2, 3, 6, 7, 8, 9};
const std::set<int> kRight = {2, 3, 4, 5, 8, 9, 10, 11};
std::vector<colmap::Reconstruction> TwoOverlappingModels(
    const SyntheticScene& scene, const Eigen::Matrix3x4d& frame_b = SomeSim3()) {
  std::vector<colmap::Reconstruction> models;
  models.push_back(scene.Model(kLeft));
  models.push_back(scene.Model(kRight, frame_b));
  return models;
}

TEST(ModelMerger, Sim3FromCommonPointsRecoversTheTransform) {
  const SyntheticScene scene(2, 6, 3000, 1);
  const colmap::Reconstruction a = scene.Model(kLeft);
  const colmap::Reconstruction b = scene.Model(kRight, SomeSim3());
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
  std::vector<colmap::Reconstruction> models = TwoOverlappingModels(scene);
  ModelMerger merger{MergeOptions()};
  const auto merged = merger.Merge(std::move(models));
  ASSERT_EQ(merged.size(), 1u);
  ASSERT_EQ(merger.Log().size(), 1u);
  EXPECT_TRUE(merger.Log()[0].success);
  EXPECT_EQ(merged[0].NumRegImages(), 12u);
  std::set<int> all = kLeft;
  all.insert(kRight.begin(), kRight.end());
  // Every world point seen twice is one track, none duplicated or lost,
  // except those seen exactly once on each side (no shared observation).
  const size_t expected = scene.NumPointsSeenTwice(all);
  EXPECT_LE(merged[0].NumPoints3D(), expected);
  EXPECT_GE(merged[0].NumPoints3D(), expected * 95 / 100);
  EXPECT_LT(merged[0].ComputeMeanReprojectionError(), 1e-6);
}

TEST(ModelMerger, CountsWhatBecameOfEveryPoint) {
  const SyntheticScene scene(2, 6, 3000, 5);
  std::vector<colmap::Reconstruction> models = TwoOverlappingModels(scene);
  const colmap::Reconstruction& a = models[0];
  colmap::Reconstruction& b = models[1];
  const auto common = FindCommonPoints(a, b);
  ASSERT_GE(common.size(), 2u);
  const MergedPointCounts before = CountMergedPoints(a, b);
  EXPECT_EQ(before.kept + before.fused + before.conflicting, b.NumPoints3D());
  EXPECT_GT(before.kept, 100u);
  EXPECT_GT(before.fused, 100u);
  EXPECT_EQ(before.conflicting, 0u);
  // Join two fused points of b whose observations are all in common images
  // into one: it then observes two points of a, and is dropped.
  std::vector<colmap::point3D_t> only_common;
  for (const auto& [id, point] : b.Points3D()) {
    bool all_common = true;
    for (const auto& el : point.Track().Elements()) {
      all_common &= a.ExistsImage(el.image_id);
    }
    if (all_common && point.Track().Length() == 2) only_common.push_back(id);
    if (only_common.size() == 2) break;
  }
  ASSERT_EQ(only_common.size(), 2u);
  b.MergePoints3D(only_common[0], only_common[1]);
  const MergedPointCounts counts = CountMergedPoints(a, b);
  EXPECT_EQ(counts.conflicting, 1u);
  EXPECT_EQ(counts.fused, before.fused - 2);
  EXPECT_EQ(counts.kept, before.kept);

  ModelMerger merger{MergeOptions()};
  const size_t points_a = a.NumPoints3D(), points_b = b.NumPoints3D();
  const auto merged = merger.Merge(std::move(models));
  ASSERT_EQ(merged.size(), 1u);
  const MergeLogEntry& entry = merger.Log()[0];
  EXPECT_EQ(entry.points_a, points_a);
  EXPECT_EQ(entry.points_b, points_b);
  EXPECT_EQ(entry.counts.kept, counts.kept);
  EXPECT_EQ(entry.counts.fused, counts.fused);
  // Each kept point is one more point of the merged model, fused and
  // dropped ones none (COLMAP's merge agrees with the counts).
  EXPECT_EQ(entry.points_after, points_a + counts.kept);
  EXPECT_EQ(merged[0].NumPoints3D(), entry.points_after);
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

// A shift of the frame by `offset` metres east.
Eigen::Matrix3x4d Shift(const double offset) {
  Eigen::Matrix3x4d m = Eigen::Matrix3x4d::Identity();
  m(0, 3) = offset;
  return m;
}

PriorFrames BothInThePriorsFrame(const double tolerance) {
  PriorFrames frames;
  frames.georeferenced = {true, true};
  frames.tolerance = tolerance;
  return frames;
}

TEST(ModelMerger, ModelsInThePriorsFrameMergeWhereTheSim3Fails) {
  const SyntheticScene scene(2, 6, 3000, 6);
  MergeOptions options;
  options.min_common_points = 100000;  // no Sim3 can hold
  {
    // Without priors: two models.
    ModelMerger merger(options);
    EXPECT_EQ(merger.Merge(TwoOverlappingModels(scene, Shift(0))).size(), 2u);
  }
  // Both in the priors' frame (here: the same frame, 0.3 m apart): merged
  // as they stand, every image once.
  ModelMerger merger(options);
  const PriorFrames frames = BothInThePriorsFrame(1.0);
  const auto merged =
      merger.Merge(TwoOverlappingModels(scene, Shift(0.3)), nullptr, &frames);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(merged[0].NumRegImages(), 12u);
  ASSERT_EQ(merger.Log().size(), 1u);
  const MergeLogEntry& entry = merger.Log()[0];
  EXPECT_TRUE(entry.success);
  EXPECT_TRUE(entry.by_priors);
  EXPECT_NEAR(entry.common_distance, 0.3, 1e-9);
  EXPECT_NE(entry.reason.find("too few common points"), std::string::npos);
  EXPECT_NE(entry.reason.find("merged in the priors' frame"), std::string::npos);
  // A common image (index 2, id 3) keeps model a's pose (the larger model;
  // here equal: the first), not b's 0.3 m east.
  EXPECT_LT((merged[0].Image(3).ProjectionCenter() - Eigen::Vector3d(40, 0, 40)).norm(),
            1e-9);
}

TEST(ModelMerger, PriorsFarApartKeepTheModelsSeparate) {
  const SyntheticScene scene(2, 6, 3000, 7);
  MergeOptions options;
  options.min_common_points = 100000;
  ModelMerger merger(options);
  const PriorFrames frames = BothInThePriorsFrame(1.0);
  const auto merged =
      merger.Merge(TwoOverlappingModels(scene, Shift(5)), nullptr, &frames);
  EXPECT_EQ(merged.size(), 2u);
  ASSERT_EQ(merger.Log().size(), 1u);
  EXPECT_FALSE(merger.Log()[0].success);
  EXPECT_NEAR(merger.Log()[0].common_distance, 5, 1e-9);
  EXPECT_NE(merger.Log()[0].reason.find("5.00 m apart"), std::string::npos);
}

TEST(ModelMerger, ASim3AgainstThePriorsIsRefused) {
  const SyntheticScene scene(2, 6, 3000, 8);
  // b 100 m off: its Sim3 from the points holds, but moves b's cameras by
  // 100 m, which two models in the priors' frame cannot be apart.
  {
    ModelMerger merger{MergeOptions()};
    const PriorFrames frames = BothInThePriorsFrame(10.0);
    const auto merged =
        merger.Merge(TwoOverlappingModels(scene, Shift(100)), nullptr, &frames);
    EXPECT_EQ(merged.size(), 2u);
    ASSERT_EQ(merger.Log().size(), 1u);
    const MergeLogEntry& entry = merger.Log()[0];
    EXPECT_FALSE(entry.success);
    EXPECT_NEAR(entry.sim3_displacement, 100, 1e-6);
    EXPECT_NE(entry.reason.find("the Sim3 moves the cameras 100.00 m"),
              std::string::npos);
  }
  // Only one of them in the priors' frame: the Sim3 decides.
  {
    ModelMerger merger{MergeOptions()};
    PriorFrames frames = BothInThePriorsFrame(10.0);
    frames.georeferenced[1] = false;
    const auto merged =
        merger.Merge(TwoOverlappingModels(scene, Shift(100)), nullptr, &frames);
    ASSERT_EQ(merged.size(), 1u);
    EXPECT_TRUE(merger.Log()[0].success);
    EXPECT_FALSE(merger.Log()[0].by_priors);
  }
  // A Sim3 that agrees with the priors' frame merges as without them.
  {
    ModelMerger merger{MergeOptions()};
    const PriorFrames frames = BothInThePriorsFrame(10.0);
    const auto merged =
        merger.Merge(TwoOverlappingModels(scene, Shift(2)), nullptr, &frames);
    ASSERT_EQ(merged.size(), 1u);
    EXPECT_TRUE(merger.Log()[0].success);
    EXPECT_FALSE(merger.Log()[0].by_priors);
    EXPECT_NEAR(merger.Log()[0].sim3_displacement, 2, 1e-6);
  }
}

TEST(ModelMerger, CameraDistances) {
  const SyntheticScene scene(2, 6, 500, 9);
  const colmap::Reconstruction a = scene.Model(kLeft);
  const colmap::Reconstruction b = scene.Model(kRight, Shift(3));
  EXPECT_NEAR(CommonCameraDistance(a, b), 3, 1e-9);
  EXPECT_NEAR(CameraDisplacement(b, Shift(-4)), 4, 1e-9);
  EXPECT_EQ(CommonCameraDistance(scene.Model({0, 1}), scene.Model({4, 5})), -1);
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
