#include "parallel_sfm/georeference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include "parallel_sfm/global_refinement.h"
#include "parallel_sfm/synthetic_scene_test_util.h"
#include "util/string.h"

namespace colmap_ext {
namespace parallel_sfm {
namespace {

std::set<int> AllImages(const testing::SyntheticScene& scene) {
  std::set<int> all;
  for (int i = 0; i < scene.NumImages(); ++i) all.insert(i);
  return all;
}

// The scene's true camera centres (the world frame of SyntheticScene).
std::unordered_map<std::string, Eigen::Vector3d> TrueCentres(
    const testing::SyntheticScene& scene) {
  const colmap::Reconstruction world = scene.Model(AllImages(scene));
  std::unordered_map<std::string, Eigen::Vector3d> centres;
  for (const colmap::image_t id : world.RegImageIds()) {
    centres[world.Image(id).Name()] = world.Image(id).ProjectionCenter();
  }
  return centres;
}

// world -> a frame scaled by 0.1, turned 30 degrees about z and shifted.
Eigen::Matrix3x4d ArbitraryFrame() {
  Eigen::Matrix3x4d frame;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  frame.block<3, 3>(0, 0) = 0.1 * r;
  frame.col(3) = Eigen::Vector3d(4, -2, 1);
  return frame;
}

PositionPriors Priors(std::unordered_map<std::string, Eigen::Vector3d> positions,
                      const double std_dev) {
  GeoreferenceOptions options;
  options.prior_position_std = std_dev;
  options.prior_height_std = std_dev;
  return PositionPriors::WithOptions(std::move(positions), options);
}

double LargestOffset(const PriorFit& fit, const bool with_rejected) {
  double largest = 0;
  for (const auto& r : fit.residuals) {
    if (!r.rejected || with_rejected) largest = std::max(largest, r.offset.norm());
  }
  return largest;
}

TEST(AlignToPriors, PutsTheModelInThePriorsFrameAndRejectsAFarPrior) {
  const testing::SyntheticScene scene(3, 4, 2000, 3);
  colmap::Reconstruction model = scene.Model(AllImages(scene), ArbitraryFrame());
  auto centres = TrueCentres(scene);
  centres["image7"] += Eigen::Vector3d(100, 0, 0);
  const PositionPriors priors = Priors(centres, 5);
  const PriorFit fit = AlignToPriors(priors, &model);
  ASSERT_TRUE(fit.georeferenced);
  EXPECT_FALSE(fit.collinear);
  EXPECT_EQ(fit.num_registered, 12u);
  EXPECT_EQ(fit.num_priors, 12u);
  EXPECT_EQ(fit.num_rejected, 1u);
  EXPECT_NEAR(fit.scale, 10, 1e-6);
  EXPECT_LT(LargestOffset(fit, false), 1e-6);
  EXPECT_LT(fit.rms_horizontal + fit.rms_height, 1e-6);
  for (const auto& r : fit.residuals) {
    EXPECT_EQ(r.rejected, r.image_name == "image7") << r.image_name;
  }
  EXPECT_EQ(AcceptedPriors(priors, fit).positions.count("image7"), 0u);
  EXPECT_EQ(AcceptedPriors(priors, fit).positions.size(), 11u);
}

TEST(AlignToPriors, LeavesTheModelAloneWithFewerThanThreePriors) {
  const testing::SyntheticScene scene(3, 4, 2000, 3);
  colmap::Reconstruction model = scene.Model(AllImages(scene), ArbitraryFrame());
  const Eigen::Vector3d before = model.Image(1).ProjectionCenter();
  const auto centres = TrueCentres(scene);
  const PriorFit fit = AlignToPriors(
      Priors({{"image0", centres.at("image0")}, {"image5", centres.at("image5")}}, 5),
      &model);
  EXPECT_FALSE(fit.georeferenced);
  EXPECT_EQ(fit.num_priors, 2u);
  EXPECT_EQ(model.Image(1).ProjectionCenter(), before);
}

TEST(AlignToPriors, TellsPriorsOnALine) {
  const testing::SyntheticScene strip(1, 6, 1500, 4);
  colmap::Reconstruction model = strip.Model(AllImages(strip), ArbitraryFrame());
  const PriorFit fit = AlignToPriors(Priors(TrueCentres(strip), 5), &model);
  ASSERT_TRUE(fit.georeferenced);
  EXPECT_TRUE(fit.collinear);
  EXPECT_EQ(GaugeOf(nullptr), BundleGauge::kColmap);
  const ModelPriors on_a_line{Priors(TrueCentres(strip), 5), true};
  EXPECT_EQ(GaugeOf(&on_a_line), BundleGauge::kPriorsOnALine);
}

// A model shifted 3 m east of its priors (exact, but for one 100 m off):
// COLMAP's gauge keeps the shift; the priors' residuals take it out, and the
// Cauchy loss keeps the far one from pulling.
TEST(AddPriorResiduals, PullAShiftedModelOntoThePriorsDespiteAFarOne) {
  const testing::SyntheticScene scene(3, 4, 3000, 3);
  auto centres = TrueCentres(scene);
  Eigen::Matrix3x4d shifted = testing::SyntheticScene::Identity();
  shifted.col(3) = Eigen::Vector3d(3, 0, 0);
  auto priors_positions = centres;
  priors_positions["image7"] += Eigen::Vector3d(0, 100, 0);
  const ModelPriors priors{Priors(priors_positions, 1), false};

  std::unordered_set<colmap::point3D_t> all_points;
  colmap::Reconstruction without = scene.Model(AllImages(scene), shifted);
  for (const auto id : without.Point3DIds()) all_points.insert(id);
  colmap::Reconstruction with = without;

  colmap::IncrementalMapperOptions mapper;
  ASSERT_NE(AdjustOnTiePoints(mapper.GlobalBundleAdjustment(), all_points, &without)
                .outcome,
            TieAdjustment::kFailed);
  GlobalRefinementOptions refinement;
  refinement.cauchy_scale = 0;
  refinement.function_tolerance = 0;
  ASSERT_EQ(AdjustOnTiePoints(RefinementBundleOptions(refinement, mapper, &priors),
                              all_points, &with, {}, GaugeOf(&priors))
                .outcome,
            TieAdjustment::kConverged);
  const PriorFit fit_without = MeasurePriorFit(Priors(centres, 1), without, {});
  const PriorFit fit_with = MeasurePriorFit(Priors(centres, 1), with, {});
  EXPECT_GT(fit_without.rms_horizontal, 2.9);
  // The far prior still pulls, a little: 100 m at 1 m under the Cauchy loss
  // of 3 standard deviations moves the block ~0.02 m (0.02 % of it).
  EXPECT_LT(LargestOffset(fit_with, true), 0.05);

  const PriorFit final_fit = FinalPriorFit(priors.priors, with, {});
  EXPECT_EQ(final_fit.num_rejected, 1u);
  for (const auto& r : final_fit.residuals) {
    EXPECT_EQ(r.rejected, r.image_name == "image7") << r.image_name;
  }
  EXPECT_LT(final_fit.rms_horizontal, 0.05);
}

TEST(AddPriorResiduals, SkipsImagesWhosePoseIsNotInTheProblem) {
  const testing::SyntheticScene scene(3, 4, 2000, 3);
  colmap::Reconstruction model = scene.Model(AllImages(scene));
  ceres::Problem problem;
  colmap::Image& image = model.Image(1);
  problem.AddParameterBlock(image.Qvec().data(), 4);
  problem.AddParameterBlock(image.Tvec().data(), 3);
  EXPECT_EQ(AddPriorResiduals(Priors(TrueCentres(scene), 5), &model, &problem), 1u);
  EXPECT_EQ(problem.NumResidualBlocks(), 1);
}

// `model` with its images named in capture order ("img_007": image 7 of the
// scene, row by row), as a drone names them.
void NameInCaptureOrder(colmap::Reconstruction* model) {
  for (const colmap::image_t id : model->RegImageIds()) {
    model->Image(id).SetName(colmap::StringPrintf("img_%03d", id - 1));
  }
}

// Heights that drift smoothly along the flight by 40 m set the frame only;
// white noise of the same size stays in the BAs.
TEST(PriorsForRefinement, LetsDriftingHeightsSetTheFrameOnly) {
  const testing::SyntheticScene scene(5, 8, 3000, 5);
  colmap::Reconstruction truth = scene.Model(AllImages(scene));
  NameInCaptureOrder(&truth);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0, 5);
  std::unordered_map<std::string, Eigen::Vector3d> drifting, noisy;
  const int n = scene.NumImages();
  for (int i = 0; i < n; ++i) {
    const colmap::Image& image = truth.Image(i + 1);
    const double t = static_cast<double>(i) / (n - 1);
    drifting[image.Name()] =
        image.ProjectionCenter() + Eigen::Vector3d(0, 0, 40 * std::sin(M_PI * t));
    noisy[image.Name()] = image.ProjectionCenter() + Eigen::Vector3d(0, 0, normal(rng));
  }
  GeoreferenceOptions options;  // 5 m east-north, 10 m height
  colmap::Reconstruction model = scene.Model(AllImages(scene), ArbitraryFrame());
  NameInCaptureOrder(&model);
  const PositionPriors drift_priors = PositionPriors::WithOptions(drifting, options);
  const PriorFit drift_fit = AlignToPriors(drift_priors, &model);
  ASSERT_TRUE(drift_fit.georeferenced);
  EXPECT_EQ(drift_fit.num_rejected, 0u);
  EXPECT_GT(drift_fit.smooth_height, 10);
  const ModelPriors drift = PriorsForRefinement(drift_priors, drift_fit);
  EXPECT_FALSE(drift.height_in_bundle);
  EXPECT_TRUE(drift.horizontal_in_bundle);
  EXPECT_EQ(drift.priors.std_dev.z(), 10000);
  EXPECT_EQ(drift.priors.std_dev.x(), 5);

  model = scene.Model(AllImages(scene), ArbitraryFrame());
  NameInCaptureOrder(&model);
  const PositionPriors noisy_priors = PositionPriors::WithOptions(noisy, options);
  const PriorFit noisy_fit = AlignToPriors(noisy_priors, &model);
  EXPECT_LT(noisy_fit.smooth_height, 5);
  EXPECT_TRUE(PriorsForRefinement(noisy_priors, noisy_fit).height_in_bundle);
  EXPECT_EQ(PriorsForRefinement(noisy_priors, noisy_fit).priors.std_dev.z(), 10);
}

TEST(PriorsBendModel, NeedsMoreThanTheDeviationAndThePermilleOfTheExtent) {
  EXPECT_TRUE(PriorsBendModel(12, 10, 1000));
  EXPECT_FALSE(PriorsBendModel(8, 10, 1000));
  EXPECT_FALSE(PriorsBendModel(0.2, 0.1, 2000));  // a bowl under RTK priors
  EXPECT_TRUE(PriorsBendModel(3, 0.1, 2000));
}

TEST(GeoreferenceOptions, RejectNonPositiveDeviations) {
  GeoreferenceOptions options;
  EXPECT_TRUE(options.Check());
  options.prior_height_std = 0;
  EXPECT_FALSE(options.Check());
  options = GeoreferenceOptions();
  options.prior_position_std = -1;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
