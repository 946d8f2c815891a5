#include "parallel_sfm/global_refinement.h"

#include <gtest/gtest.h>

#include "parallel_sfm/synthetic_scene_test_util.h"

namespace colmap_ext {
namespace parallel_sfm {
namespace {

std::unordered_set<colmap::point3D_t> AllPoints(const colmap::Reconstruction& model) {
  std::unordered_set<colmap::point3D_t> points;
  for (const auto id : model.Point3DIds()) points.insert(id);
  return points;
}

// The model with camera 5 moved by `shift` metres along x.
colmap::Reconstruction Perturbed(const testing::SyntheticScene& scene,
                                 const double shift) {
  std::set<int> all;
  for (int i = 0; i < scene.NumImages(); ++i) all.insert(i);
  colmap::Reconstruction model = scene.Model(all);
  colmap::Image& image = model.Image(5);
  image.SetTvec(image.Tvec() + Eigen::Vector3d(shift, 0, 0));
  return model;
}

TEST(AdjustOnTiePoints, ConvergesAndMovesTheCameraBack) {
  const testing::SyntheticScene scene(3, 4, 3000, 3);
  colmap::Reconstruction model = Perturbed(scene, 0.5);
  const Eigen::Vector3d before = model.Image(5).ProjectionCenter();
  const TieAdjustmentResult result = AdjustOnTiePoints(
      colmap::IncrementalMapperOptions().GlobalBundleAdjustment(),
      AllPoints(model), &model);
  EXPECT_EQ(result.outcome, TieAdjustment::kConverged);
  EXPECT_GT(result.iterations, 0);
  EXPECT_NE(model.Image(5).ProjectionCenter(), before);
}

TEST(AdjustOnTiePoints, ReportsTheIterationLimit) {
  const testing::SyntheticScene scene(3, 4, 3000, 3);
  colmap::Reconstruction model = Perturbed(scene, 2.0);
  colmap::IncrementalMapperOptions options;
  options.ba_global_max_num_iterations = 1;
  const TieAdjustmentResult result = AdjustOnTiePoints(
      options.GlobalBundleAdjustment(), AllPoints(model), &model);
  EXPECT_EQ(result.outcome, TieAdjustment::kNotConverged);
  EXPECT_STREQ(TieAdjustmentText(result.outcome),
               "stopped at the iteration limit without converging");
}

TEST(AdjustOnTiePoints, SkipsWithoutTiePoints) {
  const testing::SyntheticScene scene(3, 4, 3000, 3);
  colmap::Reconstruction model = Perturbed(scene, 0.5);
  const Eigen::Vector3d before = model.Image(5).ProjectionCenter();
  const TieAdjustmentResult result = AdjustOnTiePoints(
      colmap::IncrementalMapperOptions().GlobalBundleAdjustment(), {}, &model);
  EXPECT_EQ(result.outcome, TieAdjustment::kSkipped);
  EXPECT_EQ(model.Image(5).ProjectionCenter(), before);
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
