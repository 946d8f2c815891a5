#include <cmath>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>

#include "base/pose.h"
#include "base/projection.h"
#include "base/reconstruction.h"
#include "tools/survey_simulator/footprint.h"
#include "tools/survey_simulator/survey_output.h"

namespace colmap_ext {
namespace simulator {
namespace {

CameraOptions SmallCamera(double k1 = 0) {
  CameraOptions camera;
  camera.width = 480;
  camera.height = 360;
  camera.k1 = k1;
  return camera;
}

// Centroid of the marker-red pixels, in COLMAP image coordinates.
bool RedCentroid(const RgbImage& image, Eigen::Vector2d* centroid) {
  double sum = 0;
  Eigen::Vector2d acc(0, 0);
  for (int r = 0; r < image.height; ++r) {
    for (int c = 0; c < image.width; ++c) {
      const Eigen::Vector3i p = image.At(c, r);
      // Redness: 0 on the grey surround, 1 on the marker.
      const double w = std::max(0, p(0) - std::max(p(1), p(2)) - 40);
      if (w <= 0 || p(1) > 60) continue;
      acc += w * Eigen::Vector2d(c + 0.5, r + 0.5);
      sum += w;
    }
  }
  if (sum <= 0) return false;
  *centroid = acc / sum;
  return true;
}

Eigen::Vector2d Project(const View& view, const colmap::Camera& camera,
                        const Eigen::Vector3d& point) {
  const Eigen::Vector3d x = view.WorldToCameraRotation() * point +
                            view.WorldToCameraTranslation();
  return camera.WorldToImage(x.hnormalized());
}

TEST(FlightPlan, NadirGridAndSpacing) {
  FlightPlanOptions plan;
  plan.num_strips = 3;
  plan.stations_per_strip = 5;
  plan.position_noise = 0;
  plan.attitude_noise_deg = 0;
  const CameraOptions camera;
  const std::vector<View> views = MakeFlightPlan(plan, camera);
  ASSERT_EQ(views.size(), 15u);
  const Eigen::Vector2d footprint = NadirFootprintSize(plan, camera);
  EXPECT_NEAR((views[1].center - views[0].center).norm(),
              (1 - plan.forward_overlap) * footprint.y(), 1e-9);
  // Strip 1 flies back: its first station lies across from strip 0's last.
  EXPECT_NEAR((views[5].center - views[4].center).norm(),
              (1 - plan.side_overlap) * footprint.x(), 1e-9);
  std::set<std::string> names;
  for (const View& view : views) {
    EXPECT_NEAR(view.ViewingDirection().z(), -1, 1e-12);
    EXPECT_NEAR(view.center.z(), plan.altitude, 1e-12);
    EXPECT_NEAR((view.rotation_to_world.transpose() * view.rotation_to_world -
                 Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
    EXPECT_NEAR(view.rotation_to_world.determinant(), 1, 1e-12);
    names.insert(view.name);
  }
  EXPECT_EQ(names.size(), views.size());
  // The top of the image points along the flight direction.
  EXPECT_GT(-views[0].rotation_to_world.col(1).dot(views[1].center - views[0].center), 0);
}

TEST(FlightPlan, ObliqueRigTilts) {
  FlightPlanOptions plan;
  plan.num_strips = 1;
  plan.stations_per_strip = 2;
  plan.rig = "oblique";
  plan.attitude_noise_deg = 0;
  plan.position_noise = 0;
  const std::vector<View> views = MakeFlightPlan(plan, CameraOptions());
  ASSERT_EQ(views.size(), 10u);
  const Eigen::Vector3d forward = (views[5].center - views[0].center).normalized();
  for (int c = 1; c < 5; ++c) {
    const Eigen::Vector3d d = views[c].ViewingDirection();
    EXPECT_NEAR(std::acos(-d.z()) * 180 / M_PI, 45, 1e-9) << c;
  }
  EXPECT_GT(views[1].ViewingDirection().dot(forward), 0.7);   // forward
  EXPECT_LT(views[2].ViewingDirection().dot(forward), -0.7);  // backward
  EXPECT_NEAR(views[3].ViewingDirection().dot(forward), 0, 1e-9);
  EXPECT_EQ(views[3].center, views[0].center);  // one station, one position
}

// A plan of `strips` x `stations` flown without position or attitude noise.
FlightPlanOptions NoiselessPlan(const int strips, const int stations) {
  FlightPlanOptions plan;
  plan.num_strips = strips;
  plan.stations_per_strip = stations;
  plan.attitude_noise_deg = 0;
  plan.position_noise = 0;
  return plan;
}

TEST(FlightPlan, OrbitAimsAtItsCentre) {
  FlightPlanOptions plan = NoiselessPlan(2, 12);
  plan.pattern = "orbit";
  plan.orbit_radius = 60;
  plan.origin_x = 10;
  const std::vector<View> views = MakeFlightPlan(plan, CameraOptions());
  ASSERT_EQ(views.size(), 24u);
  const Eigen::Vector3d target(10, 0, 0);
  for (const View& v : views) {
    EXPECT_NEAR((v.center - target).head<2>().norm(), 60, 1e-9) << v.name;
    EXPECT_NEAR(v.ViewingDirection().dot((target - v.center).normalized()), 1, 1e-9);
    EXPECT_NEAR(v.rotation_to_world.col(0).z(), 0, 1e-9);  // horizon level
    EXPECT_NEAR(v.rotation_to_world.determinant(), 1, 1e-9);
  }
  EXPECT_NEAR(views[12].center.z(), 1.25 * plan.altitude, 1e-9);  // second ring
  std::set<std::string> names;
  for (const View& v : views) names.insert(v.name);
  EXPECT_EQ(names.size(), views.size());
}

TEST(FlightPlan, SecondFlightCoversTheSiteFromItsHeight) {
  FlightPlanOptions plan = NoiselessPlan(4, 10);
  plan.second_altitude = 200;
  const std::vector<View> views = MakeFlightPlan(plan, CameraOptions());
  ASSERT_EQ(views.size(), 40u + 2 * 5);
  Eigen::Vector2d low(0, 0), high(0, 0);
  for (int i = 0; i < 40; ++i) low += views[i].center.head<2>() / 40;
  for (size_t i = 40; i < views.size(); ++i) {
    EXPECT_DOUBLE_EQ(views[i].center.z(), 200);
    EXPECT_GE(views[i].strip, 4);
    high += views[i].center.head<2>() / 10;
  }
  EXPECT_LT((low - high).norm(), 1e-6);  // one site
}

TEST(SurveyOutput, TruthModelHoldsThePosesUsed) {
  FlightPlanOptions plan;
  plan.num_strips = 2;
  plan.stations_per_strip = 3;
  plan.rig = "oblique";
  const CameraOptions camera = SmallCamera(0.03);
  const std::vector<View> views = MakeFlightPlan(plan, camera);
  const std::string dir = testing::TempDir() + "/truth_model";
  std::filesystem::create_directories(dir);
  WriteTruthModel(views, camera, plan.NumCameras(), dir);
  colmap::Reconstruction model;
  model.ReadText(dir);
  ASSERT_EQ(model.NumImages(), views.size());
  ASSERT_EQ(model.NumCameras(), 5u);
  for (const View& view : views) {
    const colmap::Image* image = model.FindImageWithName(view.name);
    ASSERT_NE(image, nullptr) << view.name;
    EXPECT_NEAR((image->RotationMatrix() - view.WorldToCameraRotation()).norm(), 0, 1e-9);
    EXPECT_NEAR((image->ProjectionCenter() - view.center).norm(), 0, 1e-6);
    const colmap::Camera& cam = model.Camera(image->CameraId());
    EXPECT_EQ(cam.ModelName(), "SIMPLE_RADIAL");
    EXPECT_NEAR(cam.FocalLength(), camera.FocalPixels(), 1e-9);
    EXPECT_NEAR(cam.Params()[3], 0.03, 1e-12);
  }
}

TEST(SurveyOutput, GpsOfWorldPoints) {
  const GeoOrigin origin;
  const Eigen::Vector3d at_origin = WorldToGps(Eigen::Vector3d::Zero(), origin);
  EXPECT_NEAR(at_origin(0), origin.latitude, 1e-9);
  EXPECT_NEAR(at_origin(1), origin.longitude, 1e-9);
  EXPECT_NEAR(at_origin(2), origin.altitude, 1e-6);
  // 1 km north is about 0.009 degrees of latitude.
  const Eigen::Vector3d north = WorldToGps(Eigen::Vector3d(0, 1000, 0), origin);
  EXPECT_NEAR(north(0) - origin.latitude, 1000 / 111200.0, 2e-4);
  EXPECT_NEAR(north(1), origin.longitude, 1e-6);
}

class RenderedScene : public testing::Test {
 protected:
  static SceneOptions Options(int seed) {
    SceneOptions scene;
    scene.building_density = 0;  // the marker must not be hidden
    scene.seed = seed;
    return scene;
  }
};

TEST_F(RenderedScene, MarkerAppearsWhereTheCameraProjectsIt) {
  Scene scene(Options(3), Eigen::Vector2d(-400, -400), Eigen::Vector2d(400, 400));
  const Eigen::Vector2d marker_xy(23.0, -11.5);
  scene.Texture().AddMarker({marker_xy, 1.0});
  const Eigen::Vector3d marker(marker_xy.x(), marker_xy.y(),
                               scene.TerrainHeight(marker_xy.x(), marker_xy.y()));
  FlightPlanOptions plan;
  plan.num_strips = 1;
  plan.stations_per_strip = 1;
  plan.rig = "oblique";
  plan.attitude_noise_deg = 2;
  plan.position_noise = 0;
  const CameraOptions camera = SmallCamera(0.08);  // strong distortion
  const colmap::Camera colmap_camera = camera.ToColmap(1);
  const CameraRays rays(colmap_camera);
  // Nadir and forward oblique views, the marker off the image centre.
  std::vector<View> views = MakeFlightPlan(plan, camera);
  views[0].center.head<2>() += Eigen::Vector2d(5, -20);
  views[1].center.head<2>() = marker_xy - Eigen::Vector2d(75, 12);
  for (int c : {0, 1}) {
    const View& view = views[c];
    const Eigen::Vector2d expected = Project(view, colmap_camera, marker);
    ASSERT_GT(expected.x(), 20);
    ASSERT_LT(expected.x(), camera.width - 20);
    ASSERT_GT(expected.y(), 20);
    ASSERT_LT(expected.y(), camera.height - 20);
    Eigen::Vector2d found;
    const RgbImage rendered = RenderView(scene, rays, view);
    ASSERT_TRUE(RedCentroid(rendered, &found)) << c;
    EXPECT_LT((found - expected).norm(), 0.25)
        << "camera " << c << ": expected " << expected.transpose() << ", rendered at "
        << found.transpose();
  }
}

TEST_F(RenderedScene, DeterministicForASeedAndTextured) {
  FlightPlanOptions plan;
  plan.num_strips = 1;
  plan.stations_per_strip = 1;
  const CameraOptions camera = SmallCamera();
  const View view = MakeFlightPlan(plan, camera)[0];
  const CameraRays rays(camera.ToColmap(1));
  SceneOptions with_buildings = Options(5);
  with_buildings.building_density = 20;
  const Eigen::Vector2d lo(-300, -300), hi(300, 300);
  const Scene a(with_buildings, lo, hi), b(with_buildings, lo, hi);
  with_buildings.seed = 6;
  const Scene c(with_buildings, lo, hi);
  EXPECT_FALSE(a.Buildings().empty());
  const RgbImage ia = RenderView(a, rays, view);
  EXPECT_EQ(ia.rgb, RenderView(b, rays, view).rgb);
  EXPECT_NE(ia.rgb, RenderView(c, rays, view).rgb);
  // Texture everywhere: neighbouring 8x8 blocks differ, no flat areas.
  int flat_blocks = 0, blocks = 0;
  for (int r = 0; r + 8 <= ia.height; r += 8) {
    for (int col = 0; col + 8 <= ia.width; col += 8, ++blocks) {
      int lo_v = 255, hi_v = 0;
      for (int y = r; y < r + 8; ++y) {
        for (int x = col; x < col + 8; ++x) {
          const int g = ia.At(x, y).sum() / 3;
          lo_v = std::min(lo_v, g);
          hi_v = std::max(hi_v, g);
        }
      }
      flat_blocks += hi_v - lo_v < 4;
    }
  }
  EXPECT_LT(flat_blocks, blocks / 20);
}

TEST(Footprints, OverlapPairsAreSymmetricAndPlausible) {
  FlightPlanOptions plan;
  plan.num_strips = 3;
  plan.stations_per_strip = 6;
  plan.rig = "oblique";
  const CameraOptions camera = SmallCamera();
  const std::vector<View> views = MakeFlightPlan(plan, camera);
  const CameraRays rays(camera.ToColmap(1));
  std::vector<Footprint> footprints;
  for (const View& view : views) {
    footprints.push_back(ViewFootprint(view, rays, nullptr, 5 * plan.altitude));
  }
  EXPECT_NEAR(FootprintOverlap(footprints[0], footprints[0]), 1, 1e-9);
  // A nadir footprint on flat ground is the image rectangle scaled.
  const Eigen::Vector2d size = NadirFootprintSize(plan, camera);
  EXPECT_NEAR(FootprintArea(footprints[0]), size.prod(), 0.05 * size.prod());
  const auto pairs = OverlapPairs(views, footprints, OverlapOptions());
  std::set<std::pair<int, int>> set(pairs.begin(), pairs.end());
  EXPECT_EQ(set.size(), pairs.size());
  for (const auto& [i, j] : pairs) EXPECT_LT(i, j);
  auto index = [&](int strip, int station, int cam) {
    return (strip * plan.stations_per_strip + station) * 5 + cam;
  };
  // Consecutive nadir views (80 % forward overlap) overlap...
  EXPECT_TRUE(set.count({index(0, 0, 0), index(0, 1, 0)}));
  // ... the two ends of a strip do not, nor opposite obliques of a station.
  EXPECT_FALSE(set.count({index(0, 0, 0), index(0, 5, 0)}));
  EXPECT_FALSE(set.count({index(0, 2, 1), index(0, 2, 2)}));
  // Every view has some partner.
  std::vector<int> degree(views.size(), 0);
  for (const auto& [i, j] : pairs) { ++degree[i]; ++degree[j]; }
  for (size_t v = 0; v < views.size(); ++v) EXPECT_GT(degree[v], 0) << views[v].name;
}

}  // namespace
}  // namespace simulator
}  // namespace colmap_ext
