// Small COLMAP databases for the glue's unit tests (not part of a library).
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "base/database.h"
#include "feature/sift.h"

namespace colmap_ext {
namespace test {

// Three views of one plane, shifted by (30 px, 10 px) each: 200 features
// with distinct random descriptors, so matching is unambiguous and every
// match is an inlier of the translation.
inline std::string MakeDatabase(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name + ".db";
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  colmap::Database db(path);
  colmap::Camera camera;
  camera.InitializeWithName("SIMPLE_RADIAL", 500, 640, 480);
  const colmap::camera_t camera_id = db.WriteCamera(camera);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> x(20, 560), y(20, 400);
  std::normal_distribution<float> gauss(0, 1);
  const int n = 200;
  std::vector<Eigen::Vector2f> points(n);
  for (auto& p : points) p = {x(rng), y(rng)};
  colmap::FeatureDescriptors descriptors(n, 128);
  for (int i = 0; i < n; ++i) {
    // As SIFT's: non-negative, L2 norm 512 (what COLMAP's matcher expects).
    Eigen::VectorXf d(128);
    for (int k = 0; k < 128; ++k) d(k) = std::abs(gauss(rng));
    d *= 512 / d.norm();
    for (int k = 0; k < 128; ++k) {
      descriptors(i, k) = static_cast<uint8_t>(std::min(255.f, std::round(d(k))));
    }
  }
  for (int v = 0; v < 3; ++v) {
    colmap::Image image;
    image.SetName("view" + std::to_string(v) + ".jpg");
    image.SetCameraId(camera_id);
    const colmap::image_t id = db.WriteImage(image);
    colmap::FeatureKeypoints keypoints;
    for (const auto& p : points) keypoints.emplace_back(p.x() - 30 * v, p.y() - 10 * v);
    db.WriteKeypoints(id, keypoints);
    db.WriteDescriptors(id, descriptors);
  }
  return path;
}

// COLMAP's matching options on the CPU, one thread.
inline colmap::SiftMatchingOptions CpuMatchingOptions() {
  colmap::SiftMatchingOptions options;
  options.use_gpu = false;
  options.num_threads = 1;
  return options;
}

}  // namespace test
}  // namespace colmap_ext
