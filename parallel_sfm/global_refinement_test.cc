#include "parallel_sfm/global_refinement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "base/database.h"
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

TEST(RefinementBundleOptions, SetTheDirectSolverLimit) {
  GlobalRefinementOptions options;
  EXPECT_GT(options.max_images_direct_solver,
            colmap::BundleAdjustmentOptions().max_num_images_direct_sparse_solver);
  options.max_images_direct_solver = 12345;
  EXPECT_EQ(RefinementBundleOptions(options, colmap::IncrementalMapperOptions())
                .max_num_images_direct_sparse_solver,
            12345);
  options.max_images_direct_solver = -1;
  EXPECT_FALSE(options.Check());
}

// COLMAP's global BA of a 60-image block (above COLMAP's dense-solver
// limit of 50) with the direct-solver limit at `limit`: the solver Ceres
// used, and the camera centres.
ceres::LinearSolverType AdjustBlock(const testing::SyntheticScene& scene,
                                    const int limit,
                                    std::map<colmap::image_t, Eigen::Vector3d>* centres) {
  colmap::Reconstruction model = Perturbed(scene, 0.5);
  colmap::BundleAdjustmentOptions options =
      colmap::IncrementalMapperOptions().GlobalBundleAdjustment();
  options.print_summary = false;
  options.solver_options.minimizer_progress_to_stdout = false;
  options.solver_options.function_tolerance = 1e-12;
  options.solver_options.gradient_tolerance = 1e-12;
  options.solver_options.parameter_tolerance = 1e-12;
  options.max_num_images_direct_sparse_solver = limit;
  colmap::BundleAdjuster adjuster(options,
                                  GlobalBundleAdjustmentConfig(model.RegImageIds()));
  EXPECT_TRUE(adjuster.Solve(&model));
  for (const colmap::image_t id : model.RegImageIds()) {
    (*centres)[id] = model.Image(id).ProjectionCenter();
  }
  return adjuster.Summary().linear_solver_type_used;
}

// The limit (patches/0005) chooses the solver, and both solvers run to
// convergence find the same cameras: the limit changes how COLMAP's BA gets
// to its optimum, not the optimum (at the refinement's tolerance on real
// surveys the conjugate gradients stop short of it: docs/benchmarks.md).
TEST(RefinementBundleOptions, DirectAndIterativeSolversFindTheSameCameras) {
  const testing::SyntheticScene scene(6, 10, 6000, 11);
  ASSERT_EQ(scene.NumImages(), 60);
  std::map<colmap::image_t, Eigen::Vector3d> iterative, direct;
  EXPECT_EQ(AdjustBlock(scene, 59, &iterative), ceres::ITERATIVE_SCHUR);
  EXPECT_EQ(AdjustBlock(scene, 60, &direct), ceres::SPARSE_SCHUR);
  ASSERT_EQ(direct.size(), iterative.size());
  double largest = 0;
  for (const auto& [id, centre] : direct) {
    largest = std::max(largest, (centre - iterative.at(id)).norm());
  }
  // 0.1 mm on a 180 x 100 m block (the conjugate gradients' inexact steps
  // stop 15 um away here); 0.5 m had been undone.
  EXPECT_LT(largest, 1e-4);
  std::set<int> all;
  for (int i = 0; i < scene.NumImages(); ++i) all.insert(i);
  const Eigen::Vector3d truth = scene.Model(all).Image(5).ProjectionCenter();
  EXPECT_LT((direct.at(5) - truth).norm(), 1e-4);
  EXPECT_LT((iterative.at(5) - truth).norm(), 1e-4);
}

// A database holding `model`'s cameras, images, keypoints and, for every
// pair of images that share points, those correspondences as verified
// matches: what RefineGlobally's triangulation reads.
void WriteDatabase(const colmap::Reconstruction& model, const std::string& path) {
  colmap::Database database(path);
  for (const auto& [camera_id, camera] : model.Cameras()) {
    database.WriteCamera(camera, /*use_camera_id=*/true);
  }
  for (const auto& [image_id, image] : model.Images()) {
    database.WriteImage(image, /*use_image_id=*/true);
    colmap::FeatureKeypoints keypoints;
    for (const colmap::Point2D& point : image.Points2D()) {
      keypoints.emplace_back(point.X(), point.Y());
    }
    database.WriteKeypoints(image_id, keypoints);
  }
  std::map<std::pair<colmap::image_t, colmap::image_t>, colmap::FeatureMatches> pairs;
  for (const auto& [id, point] : model.Points3D()) {
    const auto& elements = point.Track().Elements();
    for (size_t i = 0; i < elements.size(); ++i) {
      for (size_t j = i + 1; j < elements.size(); ++j) {
        auto a = elements[i], b = elements[j];
        if (a.image_id > b.image_id) std::swap(a, b);
        pairs[{a.image_id, b.image_id}].emplace_back(a.point2D_idx, b.point2D_idx);
      }
    }
  }
  for (const auto& [pair, matches] : pairs) {
    colmap::TwoViewGeometry geometry;
    geometry.config = colmap::TwoViewGeometry::CALIBRATED;
    geometry.inlier_matches = matches;
    database.WriteTwoViewGeometry(pair.first, pair.second, geometry);
  }
}

// The poses of `images` (0-based) as a cluster's mapper would leave them had
// it estimated the shared camera's radial distortion as `k`: the scene's
// model of these images bundle-adjusted with the camera held at k, in the
// gauge of COLMAP's global BA.
std::map<colmap::image_t, colmap::Image> ClusterPoses(
    const testing::SyntheticScene& scene, const std::set<int>& images, double k) {
  colmap::Reconstruction cluster = scene.Model(images);
  cluster.Camera(1).InitializeWithName("SIMPLE_RADIAL", 500, 640, 480);
  cluster.Camera(1).Params(3) = k;
  colmap::BundleAdjustmentConfig config =
      GlobalBundleAdjustmentConfig(cluster.RegImageIds());
  config.SetConstantCamera(1);
  colmap::BundleAdjuster adjuster(colmap::BundleAdjustmentOptions(), config);
  EXPECT_TRUE(adjuster.Solve(&cluster));
  std::map<colmap::image_t, colmap::Image> poses;
  for (const colmap::image_t id : cluster.RegImageIds()) poses[id] = cluster.Image(id);
  return poses;
}

// A camera that several clusters share keeps one cluster's intrinsics in the
// merged model (COLMAP's reader makes one camera for one drone's images),
// so until the refinement adjusts it the points reproject badly in the
// images of the other clusters (brighton, 2 clusters: 12 px mean) while
// those of the first fit. Here, as on brighton (clusters of 13 of 18
// images), the clusters overlap widely: cluster A (columns 0-4 of a 3 x 6
// block) has the true camera; cluster B (columns 1-5) estimated the
// distortion as 0.1 and posed its images for that; the merged model has
// A's camera and poses and B's poses of column 5 (15 px mean error). The
// refinement must bring B's images back and keep every point. With the
// tie points chosen within 2 px (as before 2026-12-20) it adjusted the
// cameras on A's points and filtered 1,491 of 4,863 points away.
// The merged model described above, and in *cache the database it reads.
colmap::Reconstruction MergedWithOneClustersCamera(
    const testing::SyntheticScene& scene, const int cols,
    colmap::DatabaseCache* cache) {
  std::set<int> all, b;
  for (int i = 0; i < scene.NumImages(); ++i) {
    all.insert(i);
    if (i % cols >= 1) b.insert(i);
  }
  colmap::Reconstruction model = scene.Model(all);
  // The true camera as COLMAP's mapper models it (k = 0: the scene's
  // pinhole projections exactly).
  model.Camera(1).InitializeWithName("SIMPLE_RADIAL", 500, 640, 480);
  const std::string path = ::testing::TempDir() + "/refine_shared_camera.db";
  std::remove(path.c_str());
  WriteDatabase(model, path);
  cache->Load(colmap::Database(path), 15, false, {});
  std::remove(path.c_str());

  // The merged model: B's own poses of the images only B has.
  for (const auto& [id, image] : ClusterPoses(scene, b, 0.1)) {
    if (static_cast<int>(id - 1) % cols < cols - 1) continue;  // A's poses
    model.Image(id).SetQvec(image.Qvec());
    model.Image(id).SetTvec(image.Tvec());
  }
  model.FilterAllPoints3D(std::numeric_limits<double>::max(), 0.0);  // errors
  return model;
}

// The tie-point schedule whatever the model's size (the test models are
// small enough for COLMAP's refinement by default).
GlobalRefinementOptions TiePointSchedule() {
  GlobalRefinementOptions options;
  options.colmap_refinement_max_images = 0;
  return options;
}

TEST(GlobalRefinementOptions, SmallModelsTakeColmapsRefinement) {
  GlobalRefinementOptions options;
  options.colmap_refinement_max_images = 100;
  const GlobalRefinementOptions small = options.ForModel(100);
  EXPECT_TRUE(options.TakesColmapRefinement(100));
  EXPECT_TRUE(small.all_points);
  EXPECT_EQ(small.cauchy_scale, 0);
  EXPECT_EQ(small.function_tolerance, 0);
  EXPECT_EQ(small.max_images_direct_solver, options.max_images_direct_solver);
  const GlobalRefinementOptions large = options.ForModel(101);
  EXPECT_FALSE(options.TakesColmapRefinement(101));
  EXPECT_EQ(large.all_points, options.all_points);
  EXPECT_EQ(large.cauchy_scale, options.cauchy_scale);
  EXPECT_EQ(large.function_tolerance, options.function_tolerance);
  options.colmap_refinement_max_images = 0;
  EXPECT_FALSE(options.TakesColmapRefinement(0));
  EXPECT_FALSE(options.TakesColmapRefinement(2));
  EXPECT_TRUE(options.Check());
  options.colmap_refinement_max_images = -1;
  EXPECT_FALSE(options.Check());
}

TEST(RefineGlobally, KeepsThePointsOfTheClusterWhoseCameraTheMergeDropped) {
  const int rows = 3, cols = 6;
  const testing::SyntheticScene scene(rows, cols, 5000, 7);
  colmap::DatabaseCache cache;
  colmap::Reconstruction model = MergedWithOneClustersCamera(scene, cols, &cache);
  size_t far_off = 0;
  for (const auto& [id, point] : model.Points3D()) far_off += point.Error() > 4;
  const size_t num_points = model.NumPoints3D();
  ASSERT_GT(far_off, num_points / 5) << "the test needs points beyond the limits";

  const RefinementSummary summary = RefineGlobally(
      TiePointSchedule(), colmap::IncrementalMapperOptions(), cache, &model);
  EXPECT_FALSE(summary.colmap_refinement);
  EXPECT_EQ(summary.all_points_rounds, 0);
  EXPECT_EQ(summary.tie_rounds, 1);
  EXPECT_NEAR(model.Camera(1).Params(3), 0, 1e-3);
  EXPECT_LT(summary.reproj_error_after, 0.05);
  EXPECT_GE(model.NumPoints3D(), num_points);
  EXPECT_EQ(summary.points_dropped_reprojection, 0);
}

// The same merged model of 18 images with the defaults: COLMAP's
// refinement (one tie-point BA, then all points, squared, to convergence)
// keeps those points too.
TEST(RefineGlobally, ASmallModelTakesColmapsRefinementAndKeepsThePoints) {
  const int rows = 3, cols = 6;
  const testing::SyntheticScene scene(rows, cols, 5000, 7);
  colmap::DatabaseCache cache;
  colmap::Reconstruction model = MergedWithOneClustersCamera(scene, cols, &cache);
  const size_t num_points = model.NumPoints3D();
  ASSERT_TRUE(GlobalRefinementOptions().TakesColmapRefinement(model.NumRegImages()));

  const RefinementSummary summary = RefineGlobally(
      GlobalRefinementOptions(), colmap::IncrementalMapperOptions(), cache, &model);
  EXPECT_TRUE(summary.colmap_refinement);
  EXPECT_EQ(summary.tie_rounds, 1);
  EXPECT_GE(summary.all_points_rounds, 1);
  EXPECT_EQ(summary.all_points_adjustment.outcome, TieAdjustment::kConverged);
  EXPECT_NEAR(model.Camera(1).Params(3), 0, 1e-3);
  EXPECT_LT(summary.reproj_error_after, 0.05);
  EXPECT_GE(model.NumPoints3D(), num_points);
  EXPECT_EQ(summary.points_dropped_reprojection, 0);
}

// One cluster's model (nothing merged into it) goes straight to COLMAP's
// refinement: no re-estimation, no tie-point BA, the points kept.
TEST(RefineGlobally, AOneClusterModelEndsAsColmapsMapperEnds) {
  const testing::SyntheticScene scene(3, 6, 5000, 7);
  std::set<int> all;
  for (int i = 0; i < scene.NumImages(); ++i) all.insert(i);
  colmap::Reconstruction model = scene.Model(all);
  model.Camera(1).InitializeWithName("SIMPLE_RADIAL", 500, 640, 480);
  const std::string path = ::testing::TempDir() + "/refine_one_cluster.db";
  std::remove(path.c_str());
  WriteDatabase(model, path);
  colmap::DatabaseCache cache;
  cache.Load(colmap::Database(path), 15, false, {});
  std::remove(path.c_str());
  colmap::Image& image = model.Image(5);
  image.SetTvec(image.Tvec() + Eigen::Vector3d(0.3, 0, 0));
  model.FilterAllPoints3D(std::numeric_limits<double>::max(), 0.0);  // errors
  const size_t num_points = model.NumPoints3D();

  std::vector<std::string> steps;
  RefinementMonitor monitor;
  monitor.on_step = [&](const RefinementStep& step) { steps.push_back(step.name); };
  const RefinementSummary summary =
      RefineGlobally(GlobalRefinementOptions(), colmap::IncrementalMapperOptions(),
                     cache, &model, monitor, nullptr, ModelSource::kOneCluster);
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.front(), "as mapped (one cluster)");
  EXPECT_EQ(summary.tie_rounds, 0);
  EXPECT_EQ(summary.point_passes, 0);
  EXPECT_GE(summary.all_points_rounds, 1);
  EXPECT_EQ(summary.all_points_adjustment.outcome, TieAdjustment::kConverged);
  EXPECT_LT(summary.reproj_error_after, 0.05);
  EXPECT_GE(model.NumPoints3D(), num_points);
}

// The merged model above under a monitor that records the steps' names.
class MonitoredRefinement : public ::testing::Test {
 protected:
  MonitoredRefinement()
      : scene_(3, 6, 5000, 7), model_(MergedWithOneClustersCamera(scene_, 6, &cache_)) {
    monitor_.on_step = [this](const RefinementStep& step) {
      steps_.push_back(step.name);
    };
  }
  RefinementSummary Refine() {
    return RefineGlobally(TiePointSchedule(),
                          colmap::IncrementalMapperOptions(), cache_, &model_,
                          monitor_);
  }

  const testing::SyntheticScene scene_;
  colmap::DatabaseCache cache_;
  colmap::Reconstruction model_;
  RefinementMonitor monitor_;
  std::vector<std::string> steps_;
};

// The monitor hears of each step as it is done (the summary's steps, in
// order) and of the iterations of each bundle adjustment, counted up.
TEST_F(MonitoredRefinement, ReportsStepsAndIterationsAsTheyHappen) {
  std::map<std::string, int> last_iteration;
  bool counted_up = true;
  monitor_.on_iteration = [&](const std::string& adjustment, const int iteration,
                             const int max_iterations, double) {
    EXPECT_EQ(max_iterations, colmap::IncrementalMapperOptions().ba_global_max_num_iterations);
    auto it = last_iteration.find(adjustment);
    if (it != last_iteration.end() && iteration != 0) {
      counted_up = counted_up && iteration == it->second + 1;
    }
    last_iteration[adjustment] = iteration;
  };
  const RefinementSummary summary = Refine();
  ASSERT_EQ(steps_.size(), summary.steps.size());
  for (size_t i = 0; i < steps_.size(); ++i) EXPECT_EQ(steps_[i], summary.steps[i].name);
  EXPECT_TRUE(counted_up);
  EXPECT_EQ(last_iteration.count("points"), 1u);
  const std::string tie_ba =
      "cameras on " + std::to_string(summary.num_tie_points) + " tie points";
  EXPECT_EQ(last_iteration.count(tie_ba), 1u) << "the last tie-point BA";
  // The first tie-point BA moves the other cluster's images back.
  int most_tie_iterations = 0;
  for (const auto& [adjustment, iteration] : last_iteration) {
    if (adjustment.rfind("cameras on ", 0) == 0) {
      most_tie_iterations = std::max(most_tie_iterations, iteration);
    }
  }
  EXPECT_GT(most_tie_iterations, 2);
}

// A stop asked for during a bundle adjustment ends it at its next Ceres
// iteration (not when it converges) and the refinement throws Stopped
// before its next step.
TEST_F(MonitoredRefinement, StopsWithinABundleAdjustment) {
  bool stop = false;
  int tie_iterations_reported = 0;
  monitor_.stop = [&stop]() { return stop; };
  monitor_.on_iteration = [&](const std::string& adjustment, const int iteration,
                             int, double) {
    if (adjustment.rfind("cameras on ", 0) != 0) return;
    ++tie_iterations_reported;
    EXPECT_EQ(iteration, 0);
    stop = true;  // during the first tie-point BA, at its first callback
  };
  EXPECT_THROW(Refine(), Stopped);
  EXPECT_EQ(tie_iterations_reported, 1);
  EXPECT_EQ(steps_, (std::vector<std::string>{"merged"}));
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
