// Test-data generator: renders a small aerial survey of a textured ground
// plane (pinhole cameras on a lawn-mower grid, slightly tilted and rotated),
// so end-to-end tests need no downloaded images. Writes
//   OUTPUT/images/view_RRR_CCC.png   the views
//   OUTPUT/truth/cameras.txt, images.txt, points3D.txt  the true poses as a
//                                    COLMAP text model (world = ground frame)
//
// usage: synthetic_views --output DIR [--rows 3] [--cols 8] [--seed 1]
//                        [--width 640] [--height 480] [--overlap 0.75]
//                        [--prefix view]   (image names PREFIX_RRR_CCC.png)
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "util/bitmap.h"

namespace {

struct Args {
  std::string output;
  int rows = 3;
  int cols = 8;
  int seed = 1;
  int width = 640;
  int height = 480;
  double overlap = 0.75;  // forward overlap; side overlap is 0.1 less
  std::string prefix = "view";
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--output") a.output = v;
    else if (k == "--rows") a.rows = std::stoi(v);
    else if (k == "--cols") a.cols = std::stoi(v);
    else if (k == "--seed") a.seed = std::stoi(v);
    else if (k == "--width") a.width = std::stoi(v);
    else if (k == "--height") a.height = std::stoi(v);
    else if (k == "--overlap") a.overlap = std::stod(v);
    else if (k == "--prefix") a.prefix = v;
    else throw std::invalid_argument("unknown option " + k);
  }
  if (a.output.empty()) throw std::invalid_argument("--output DIR is required");
  return a;
}

// Hash-based value noise: smooth, non-repeating, seeded.
class Texture {
 public:
  explicit Texture(uint32_t seed) : seed_(seed) {}

  // Grey level in [0, 1] of the ground point (x, y), metres.
  double operator()(double x, double y) const {
    double v = 0, amplitude = 1, total = 0, scale = 1.0 / 40.0;
    for (int octave = 0; octave < 7; ++octave) {
      v += amplitude * Noise(x * scale, y * scale, octave);
      total += amplitude;
      amplitude *= 0.6;
      scale *= 2.1;
    }
    v /= total;
    // Contour bands turn the smooth noise into many blob- and edge-like
    // structures at several scales, as SIFT likes.
    return 0.5 + 0.5 * std::sin(9.0 * v + 3.0 * Noise(x / 7.0, y / 7.0, 9));
  }

 private:
  double Lattice(int64_t i, int64_t j, int octave) const {
    uint64_t h = static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                 static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^
                 (static_cast<uint64_t>(seed_) << 32) ^ octave * 0x165667B1ull;
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
    return static_cast<double>(h >> 11) / static_cast<double>(1ull << 53);
  }
  double Noise(double x, double y, int octave) const {
    const double fx = std::floor(x), fy = std::floor(y);
    const int64_t i = static_cast<int64_t>(fx), j = static_cast<int64_t>(fy);
    const double tx = x - fx, ty = y - fy;
    const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
    const double a = Lattice(i, j, octave), b = Lattice(i + 1, j, octave);
    const double c = Lattice(i, j + 1, octave), d = Lattice(i + 1, j + 1, octave);
    return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
  }
  uint32_t seed_;
};

struct View {
  std::string name;
  Eigen::Quaterniond world_to_cam;
  Eigen::Vector3d center;
};

// Camera looking down (-Z of the world) from `center`, yawed and tilted.
View MakeView(const std::string& name, const Eigen::Vector3d& center,
              double yaw, double tilt_x, double tilt_y) {
  // Nadir: camera z axis = world -Z, camera x = world X, camera y = world -Y.
  Eigen::Matrix3d nadir;
  nadir << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix() *
      nadir;
  return {name, Eigen::Quaterniond(r), center};
}

void Render(const Args& args, const Texture& texture, double focal,
            const View& view, const std::string& path) {
  colmap::Bitmap bitmap;
  bitmap.Allocate(args.width, args.height, false);
  const Eigen::Matrix3d cam_to_world = view.world_to_cam.conjugate().toRotationMatrix();
  for (int v = 0; v < args.height; ++v) {
    for (int u = 0; u < args.width; ++u) {
      double sum = 0;
      for (int s = 0; s < 4; ++s) {  // 2x2 supersampling
        const double pu = u + 0.25 + 0.5 * (s % 2), pv = v + 0.25 + 0.5 * (s / 2);
        const Eigen::Vector3d ray =
            cam_to_world * Eigen::Vector3d((pu - args.width / 2.0) / focal,
                                           (pv - args.height / 2.0) / focal, 1);
        const double t = -view.center.z() / ray.z();
        const Eigen::Vector3d p = view.center + t * ray;
        sum += texture(p.x(), p.y());
      }
      const uint8_t grey = static_cast<uint8_t>(std::lround(255 * sum / 4));
      bitmap.SetPixel(u, v, colmap::BitmapColor<uint8_t>(grey));
    }
  }
  if (!bitmap.Write(path)) throw std::runtime_error("cannot write " + path);
}

void WriteTruth(const Args& args, double focal, const std::vector<View>& views,
                const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ofstream cameras(dir / "cameras.txt");
  cameras << "# Camera list with one line of data per camera:\n"
          << "1 PINHOLE " << args.width << " " << args.height << " " << focal
          << " " << focal << " " << args.width / 2.0 << " "
          << args.height / 2.0 << "\n";
  std::ofstream images(dir / "images.txt");
  images.precision(12);
  for (size_t i = 0; i < views.size(); ++i) {
    const auto& q = views[i].world_to_cam;
    const Eigen::Vector3d t = -(q * views[i].center);
    images << i + 1 << " " << q.w() << " " << q.x() << " " << q.y() << " "
           << q.z() << " " << t.x() << " " << t.y() << " " << t.z() << " 1 "
           << views[i].name << "\n\n";
  }
  std::ofstream(dir / "points3D.txt");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = Parse(argc, argv);
    const std::filesystem::path out(args.output);
    std::filesystem::create_directories(out / "images");
    const double altitude = 100, focal = 0.8 * args.width;
    const double footprint_w = args.width / focal * altitude;
    const double footprint_h = args.height / focal * altitude;
    const double step_x = (1 - args.overlap) * footprint_w;
    const double step_y = (1.1 - args.overlap) * footprint_h;
    std::mt19937 rng(args.seed);
    std::uniform_real_distribution<double> tilt(-0.06, 0.06), jitter(-1.5, 1.5);
    const Texture texture(args.seed);
    std::vector<View> views;
    for (int r = 0; r < args.rows; ++r) {
      for (int c = 0; c < args.cols; ++c) {
        // Lawn-mower order: every other strip flown back.
        const int col = r % 2 == 0 ? c : args.cols - 1 - c;
        char suffix[32];
        std::snprintf(suffix, sizeof(suffix), "_%03d_%03d.png", r, col);
        const std::string name = args.prefix + suffix;
        const Eigen::Vector3d center(col * step_x + jitter(rng),
                                     r * step_y + jitter(rng),
                                     altitude + 3 * jitter(rng));
        const double yaw = (r % 2 == 0 ? 0 : M_PI) + tilt(rng);
        views.push_back(MakeView(name, center, yaw, tilt(rng), tilt(rng)));
        Render(args, texture, focal, views.back(),
               (out / "images" / name).string());
      }
    }
    WriteTruth(args, focal, views, out / "truth");
    std::cout << "Rendered " << views.size() << " views into " << out << "\n";
  } catch (const std::exception& e) {
    std::cerr << "ERROR: " << e.what() << "\n";
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
