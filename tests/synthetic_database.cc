// Test-data generator for retrieval at scale: writes a COLMAP database with
// N images of a lawn-mower nadir survey and F SIFT-like features per image,
// without rendering. Every feature observes a world point on the ground; its
// keypoint is the point's projection (with the point's scale), its uint8
// descriptor a noisy copy of the point's descriptor, which itself varies
// around one of a few thousand shared "appearance classes" (so descriptors
// repeat across the survey, as textures do). Also writes the ground-truth
// pairs: images whose footprints overlap by at least --min_overlap of the
// footprint area, one "name1 name2" per line.
//
// usage: synthetic_database --database_path DB --truth_pairs FILE
//          [--num_images 1000] [--num_features 2000] [--forward_overlap 0.8]
//          [--side_overlap 0.7] [--min_overlap 0.2] [--seed 1]
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "base/database.h"

namespace {

struct Args {
  std::string database_path, truth_pairs;
  int num_images = 1000, num_features = 2000, seed = 1;
  double forward_overlap = 0.8, side_overlap = 0.7, min_overlap = 0.2;
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--database_path") a.database_path = v;
    else if (k == "--truth_pairs") a.truth_pairs = v;
    else if (k == "--num_images") a.num_images = std::stoi(v);
    else if (k == "--num_features") a.num_features = std::stoi(v);
    else if (k == "--forward_overlap") a.forward_overlap = std::stod(v);
    else if (k == "--side_overlap") a.side_overlap = std::stod(v);
    else if (k == "--min_overlap") a.min_overlap = std::stod(v);
    else if (k == "--seed") a.seed = std::stoi(v);
    else throw std::invalid_argument("unknown option " + k);
  }
  if (a.database_path.empty() || a.truth_pairs.empty()) {
    throw std::invalid_argument("--database_path and --truth_pairs are required");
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

constexpr int kWidth = 1024, kHeight = 768;
constexpr double kFocal = 900, kAltitude = 100;
constexpr int kNumClasses = 4000, kDim = 128;

struct World {
  double footprint_w = kWidth / kFocal * kAltitude;
  double footprint_h = kHeight / kFocal * kAltitude;
  std::vector<Eigen::Vector2d> centers;  // per image
  // Points in a uniform grid of cells, for the footprint queries.
  double cell = 0, min_x = 0, min_y = 0;
  int cells_x = 0, cells_y = 0;
  std::vector<std::vector<uint32_t>> cell_points;
  std::vector<Eigen::Vector2f> xy;
  std::vector<float> scale;
  std::vector<uint16_t> appearance_class;
  std::vector<uint64_t> point_seed;
};

World MakeWorld(const Args& a) {
  World w;
  const double step_x = (1 - a.forward_overlap) * w.footprint_w;
  const double step_y = (1 - a.side_overlap) * w.footprint_h;
  const int cols = std::max(1, static_cast<int>(std::round(std::sqrt(
                                   a.num_images * step_y / step_x))));
  for (int i = 0; i < a.num_images; ++i) {
    const int r = i / cols, c = r % 2 == 0 ? i % cols : cols - 1 - i % cols;
    w.centers.emplace_back(c * step_x, r * step_y);
  }
  double max_x = 0, max_y = 0;
  for (const auto& c : w.centers) { max_x = std::max(max_x, c.x()); max_y = std::max(max_y, c.y()); }
  w.min_x = -w.footprint_w / 2;
  w.min_y = -w.footprint_h / 2;
  const double area = (max_x + w.footprint_w) * (max_y + w.footprint_h);
  const double density = a.num_features / (w.footprint_w * w.footprint_h);
  const size_t num_points = static_cast<size_t>(density * area);
  w.cell = std::min(w.footprint_w, w.footprint_h) / 4;
  w.cells_x = static_cast<int>((max_x + w.footprint_w) / w.cell) + 1;
  w.cells_y = static_cast<int>((max_y + w.footprint_h) / w.cell) + 1;
  w.cell_points.resize(static_cast<size_t>(w.cells_x) * w.cells_y);
  Random rng(a.seed);
  for (size_t p = 0; p < num_points; ++p) {
    const float x = w.min_x + rng.Uniform() * (max_x + w.footprint_w);
    const float y = w.min_y + rng.Uniform() * (max_y + w.footprint_h);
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

// SIFT-like: non-negative, a few strong bins, L2-normalised to 512, uint8.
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
  const Eigen::Vector2d& c = w.centers[i];
  const double x0 = c.x() - w.footprint_w / 2, y0 = c.y() - w.footprint_h / 2;
  colmap::FeatureKeypoints keypoints;
  std::vector<uint32_t> points;
  const int cx0 = std::max(0, static_cast<int>((x0 - w.min_x) / w.cell));
  const int cy0 = std::max(0, static_cast<int>((y0 - w.min_y) / w.cell));
  const int cx1 = std::min(w.cells_x - 1, static_cast<int>((x0 + w.footprint_w - w.min_x) / w.cell));
  const int cy1 = std::min(w.cells_y - 1, static_cast<int>((y0 + w.footprint_h - w.min_y) / w.cell));
  for (int cy = cy0; cy <= cy1; ++cy) {
    for (int cx = cx0; cx <= cx1; ++cx) {
      for (const uint32_t p : w.cell_points[static_cast<size_t>(cy) * w.cells_x + cx]) {
        const double u = (w.xy[p].x() - x0) * kFocal / kAltitude;
        const double v = (w.xy[p].y() - y0) * kFocal / kAltitude;
        if (u < 0 || v < 0 || u >= kWidth || v >= kHeight) continue;
        points.push_back(p);
        keypoints.emplace_back(u, v, w.scale[p], 0.0f);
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
  image.SetName("image_" + std::to_string(i) + ".jpg");
  image.SetCameraId(1);
  const colmap::image_t id = db->WriteImage(image);
  db->WriteKeypoints(id, keypoints);
  db->WriteDescriptors(id, descriptors);
}

void WriteTruth(const Args& a, const World& w) {
  std::ofstream out(a.truth_pairs);
  const double area = w.footprint_w * w.footprint_h;
  for (int i = 0; i < a.num_images; ++i) {
    for (int j = i + 1; j < a.num_images; ++j) {
      const double ox = w.footprint_w - std::abs(w.centers[i].x() - w.centers[j].x());
      const double oy = w.footprint_h - std::abs(w.centers[i].y() - w.centers[j].y());
      if (ox > 0 && oy > 0 && ox * oy >= a.min_overlap * area) {
        out << "image_" << i << ".jpg image_" << j << ".jpg\n";
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = Parse(argc, argv);
    const World world = MakeWorld(args);
    const std::vector<float> classes = ClassDescriptors(args.seed + 1);
    colmap::Database db(args.database_path);
    colmap::Camera camera;
    camera.InitializeWithName("SIMPLE_RADIAL", kFocal, kWidth, kHeight);
    db.WriteCamera(camera);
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
