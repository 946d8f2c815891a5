// Test-data generator for retrieval at scale: writes a COLMAP database with
// N images of a nadir lawn-mower survey and F SIFT-like features per image,
// without rendering. The flight plan, camera and ground-truth pairs are the
// survey simulator's (tools/survey_simulator: same plan, same footprint
// overlap definition), the ground is the plane z = 0. Every feature observes
// a world point; its keypoint is the point's projection through the view's
// pose (with the point's scale), its uint8 descriptor a noisy copy of the
// point's descriptor, which itself varies around one of a few thousand shared
// "appearance classes" (so descriptors repeat across the survey, as textures
// do). For retrieval (retrieval_only) only: the descriptors do not match
// under COLMAP's matchers (ClassDescriptors). The truth pairs file has one
// "name1 name2" line per pair. With
// --position_noise >= 0 each image also gets a GPS prior (WGS84, as
// feature_extractor stores EXIF positions): its camera centre plus a normal
// error of that many metres per axis.
//
// usage: synthetic_database --database_path DB --truth_pairs FILE
//          [--num_images 1000] [--num_features 2000] [--forward_overlap 0.8]
//          [--side_overlap 0.7] [--min_overlap 0.2] [--seed 1]
//          [--position_noise -1]
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "base/database.h"
#include "tools/survey_simulator/footprint.h"
#include "tools/survey_simulator/survey_output.h"

namespace {

struct Args {
  std::string database_path, truth_pairs;
  int num_images = 1000, num_features = 2000, seed = 1;
  double forward_overlap = 0.8, side_overlap = 0.7, min_overlap = 0.2;
  // Metres per axis of the GPS priors' error; < 0 writes no priors.
  double position_noise = -1;
};

// Throws std::invalid_argument (Boost's message) for an unknown option, a
// flag without its value or a value of the wrong type.
Args Parse(int argc, char** argv) {
  namespace po = boost::program_options;
  Args a;
  po::options_description options("synthetic_database");
  options.add_options()
      ("help,h", "this help")
      ("database_path", po::value(&a.database_path)->required(), "new database")
      ("truth_pairs", po::value(&a.truth_pairs)->required(), "truth pairs file")
      ("num_images", po::value(&a.num_images)->default_value(a.num_images), "images")
      ("num_features", po::value(&a.num_features)->default_value(a.num_features),
       "features per image")
      ("forward_overlap", po::value(&a.forward_overlap)->default_value(a.forward_overlap),
       "forward overlap of the plan")
      ("side_overlap", po::value(&a.side_overlap)->default_value(a.side_overlap),
       "side overlap of the plan")
      ("min_overlap", po::value(&a.min_overlap)->default_value(a.min_overlap),
       "footprint overlap that makes a truth pair")
      ("seed", po::value(&a.seed)->default_value(a.seed), "random seed")
      ("position_noise", po::value(&a.position_noise)->default_value(a.position_noise),
       "GPS prior error (m per axis); < 0: no priors");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, options), vm);
    if (vm.count("help")) {
      std::cout << options << "\n";
      std::exit(EXIT_SUCCESS);
    }
    po::notify(vm);
  } catch (const po::error& e) {
    throw std::invalid_argument(e.what());
  }
  if (std::filesystem::exists(a.database_path)) {
    throw std::invalid_argument(a.database_path + " exists; give a new path");
  }
  if (a.num_images < 2 || a.num_features < 1) {
    throw std::invalid_argument("need >= 2 images and >= 1 feature");
  }
  return a;
}

// Fast deterministic randomness (xorshift64*).
class Random {
 public:
  explicit Random(uint64_t seed) : s_(seed * 0x9E3779B97F4A7C15ull + 1) {}
  uint64_t Next() {
    s_ ^= s_ >> 12; s_ ^= s_ << 25; s_ ^= s_ >> 27;
    return s_ * 0x2545F4914F6CDD1Dull;
  }
  double Uniform() { return (Next() >> 11) * (1.0 / 9007199254740992.0); }
  // Roughly normal: sum of 4 uniforms, unit variance.
  double Normal() {
    return (Uniform() + Uniform() + Uniform() + Uniform() - 2.0) * 1.7320508;
  }

 private:
  uint64_t s_;
};

namespace sim = colmap_ext::simulator;
constexpr int kNumClasses = 4000, kDim = 128;

struct World {
  sim::CameraOptions camera;
  colmap::Camera colmap_camera;
  std::vector<sim::View> views;
  std::vector<sim::Footprint> footprints;
  // Points in a uniform grid of cells, for the footprint queries.
  double cell = 0, min_x = 0, min_y = 0;
  int cells_x = 0, cells_y = 0;
  std::vector<std::vector<uint32_t>> cell_points;
  std::vector<Eigen::Vector2f> xy;
  std::vector<float> scale;
  std::vector<uint16_t> appearance_class;
  std::vector<uint64_t> point_seed;
  // Each view's GPS error (zero without priors).
  std::vector<Eigen::Vector3d> gps_errors;
};

// The simulator's plan with about as many strips as a square area needs.
std::vector<sim::View> MakeViews(const Args& a, const sim::CameraOptions& camera) {
  sim::FlightPlanOptions plan;
  plan.forward_overlap = a.forward_overlap;
  plan.side_overlap = a.side_overlap;
  plan.seed = a.seed;
  plan.prefix = "image";
  const Eigen::Vector2d footprint = sim::NadirFootprintSize(plan, camera);
  const double along = (1 - plan.forward_overlap) * footprint.y();
  const double across = (1 - plan.side_overlap) * footprint.x();
  plan.num_strips = std::max(1, static_cast<int>(std::round(
                                    std::sqrt(a.num_images * along / across))));
  plan.stations_per_strip = (a.num_images + plan.num_strips - 1) / plan.num_strips;
  std::vector<sim::View> views = sim::MakeFlightPlan(plan, camera);
  views.resize(a.num_images);
  return views;
}

World MakeWorld(const Args& a) {
  World w;
  w.colmap_camera = w.camera.ToColmap(1);
  w.views = MakeViews(a, w.camera);
  w.gps_errors = sim::GpsErrors(w.views, std::max(0.0, a.position_noise), a.seed);
  const sim::CameraRays rays(w.colmap_camera);
  Eigen::AlignedBox2d box;
  double footprint_area = 0;
  for (const sim::View& view : w.views) {
    w.footprints.push_back(sim::ViewFootprint(view, rays, nullptr, 1e4));
    for (const auto& p : w.footprints.back()) box.extend(p);
    footprint_area += sim::FootprintArea(w.footprints.back());
  }
  footprint_area /= w.views.size();
  w.min_x = box.min().x();
  w.min_y = box.min().y();
  const Eigen::Vector2d size = box.sizes();
  const double density = a.num_features / footprint_area;
  const size_t num_points = static_cast<size_t>(density * size.prod());
  w.cell = std::sqrt(footprint_area) / 4;
  w.cells_x = static_cast<int>(size.x() / w.cell) + 1;
  w.cells_y = static_cast<int>(size.y() / w.cell) + 1;
  w.cell_points.resize(static_cast<size_t>(w.cells_x) * w.cells_y);
  Random rng(a.seed);
  for (size_t p = 0; p < num_points; ++p) {
    const float x = w.min_x + rng.Uniform() * size.x();
    const float y = w.min_y + rng.Uniform() * size.y();
    w.xy.emplace_back(x, y);
    w.scale.push_back(1.5f * std::exp(2.0 * rng.Uniform()));  // 1.5..11 px
    w.appearance_class.push_back(rng.Next() % kNumClasses);
    w.point_seed.push_back(rng.Next());
    const int cx = static_cast<int>((x - w.min_x) / w.cell);
    const int cy = static_cast<int>((y - w.min_y) / w.cell);
    w.cell_points[static_cast<size_t>(cy) * w.cells_x + cx].push_back(p);
  }
  return w;
}

// SIFT-like: non-negative, a few strong bins, uint8. Not L2-normalised to
// 512 as COLMAP's SIFT is, so COLMAP's matchers find no matches between
// them (a 2,500-image database: 12,887 pairs, none matched): the databases
// are for retrieval only.
std::vector<float> ClassDescriptors(uint64_t seed) {
  Random rng(seed);
  std::vector<float> d(static_cast<size_t>(kNumClasses) * kDim);
  for (int c = 0; c < kNumClasses; ++c) {
    for (int j = 0; j < kDim; ++j) {
      const double u = rng.Uniform();
      d[c * kDim + j] = static_cast<float>(u * u * u * 255);
    }
  }
  return d;
}

void WriteImage(const Args& a, const World& w, const std::vector<float>& classes,
                int i, colmap::Database* db) {
  const sim::View& view = w.views[i];
  Eigen::AlignedBox2d box;
  for (const auto& p : w.footprints[i]) box.extend(p);
  const Eigen::Matrix3d rotation = view.WorldToCameraRotation();
  const Eigen::Vector3d translation = view.WorldToCameraTranslation();
  colmap::FeatureKeypoints keypoints;
  std::vector<uint32_t> points;
  const int cx0 = std::max(0, static_cast<int>((box.min().x() - w.min_x) / w.cell));
  const int cy0 = std::max(0, static_cast<int>((box.min().y() - w.min_y) / w.cell));
  const int cx1 = std::min(w.cells_x - 1, static_cast<int>((box.max().x() - w.min_x) / w.cell));
  const int cy1 = std::min(w.cells_y - 1, static_cast<int>((box.max().y() - w.min_y) / w.cell));
  const double width = w.camera.width, height = w.camera.height;
  for (int cy = cy0; cy <= cy1; ++cy) {
    for (int cx = cx0; cx <= cx1; ++cx) {
      for (const uint32_t p : w.cell_points[static_cast<size_t>(cy) * w.cells_x + cx]) {
        const Eigen::Vector3d x =
            rotation * Eigen::Vector3d(w.xy[p].x(), w.xy[p].y(), 0) + translation;
        if (x.z() <= 0) continue;
        const Eigen::Vector2d uv = w.colmap_camera.WorldToImage(x.hnormalized());
        if (uv.x() < 0 || uv.y() < 0 || uv.x() >= width || uv.y() >= height) continue;
        points.push_back(p);
        keypoints.emplace_back(uv.x(), uv.y(), w.scale[p], 0.0f);
      }
    }
  }
  Random rng(a.seed * 7919ull + i);
  colmap::FeatureDescriptors descriptors(points.size(), kDim);
  for (size_t k = 0; k < points.size(); ++k) {
    const uint32_t p = points[k];
    Random point_rng(w.point_seed[p]);
    const float* base = &classes[w.appearance_class[p] * kDim];
    for (int j = 0; j < kDim; ++j) {
      // Point-specific variation (fixed per point) plus view noise.
      const double value = base[j] + 25 * point_rng.Normal() + 12 * rng.Normal();
      descriptors(k, j) = static_cast<uint8_t>(std::clamp(value, 0.0, 255.0));
    }
  }
  colmap::Image image;
  image.SetName(view.name);
  image.SetCameraId(1);
  if (a.position_noise >= 0) {
    image.SetTvecPrior(sim::WorldToGps(view.center + w.gps_errors[i], sim::GeoOrigin()));
  }
  const colmap::image_t id = db->WriteImage(image);
  db->WriteKeypoints(id, keypoints);
  db->WriteDescriptors(id, descriptors);
}

void WriteTruth(const Args& a, const World& w) {
  sim::OverlapOptions overlap;
  overlap.min_overlap = a.min_overlap;
  sim::WritePairs(w.views, sim::OverlapPairs(w.views, w.footprints, overlap), a.truth_pairs);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = Parse(argc, argv);
    const World world = MakeWorld(args);
    const std::vector<float> classes = ClassDescriptors(args.seed + 1);
    colmap::Database db(args.database_path);
    db.WriteCamera(world.colmap_camera);
    constexpr int kBatch = 200;
    for (int first = 0; first < args.num_images; first += kBatch) {
      colmap::DatabaseTransaction transaction(&db);
      for (int i = first; i < std::min(args.num_images, first + kBatch); ++i) {
        WriteImage(args, world, classes, i, &db);
      }
    }
    WriteTruth(args, world);
    std::cout << "Wrote " << args.num_images << " images, " << world.xy.size()
              << " world points to " << args.database_path << "\n";
  } catch (const std::exception& e) {
    std::cerr << "ERROR: " << e.what() << "\n";
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
