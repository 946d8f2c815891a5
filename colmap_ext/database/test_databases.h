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

// A temporary database path, with no file left from an earlier run.
inline std::string NewDatabasePath(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name + ".db";
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  return path;
}

// The one 640 x 480 camera of the test databases.
inline colmap::camera_t WriteTestCamera(colmap::Database* db) {
  colmap::Camera camera;
  camera.InitializeWithName("SIMPLE_RADIAL", 500, 640, 480);
  return db->WriteCamera(camera);
}

// Three views of one plane, shifted by (30 px, 10 px) each: 200 features
// with distinct random descriptors, so matching is unambiguous and every
// match is an inlier of the translation.
inline std::string MakeDatabase(const std::string& name) {
  const std::string path = NewDatabasePath(name);
  colmap::Database db(path);
  const colmap::camera_t camera_id = WriteTestCamera(&db);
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

// MakeDatabase's three views of one plane (images 1-3), and image 4: the
// same keypoints with unrelated descriptors.
inline std::string MakeDatabaseWithAStranger(const std::string& name) {
  const std::string path = MakeDatabase(name);
  colmap::Database db(path);
  colmap::Image image;
  image.SetName("stranger.jpg");
  image.SetCameraId(db.ReadAllCameras().front().CameraId());
  const colmap::image_t id = db.WriteImage(image);
  const colmap::FeatureKeypoints keypoints = db.ReadKeypoints(1);
  colmap::FeatureDescriptors descriptors(keypoints.size(), 128);
  std::mt19937 rng(99);
  std::normal_distribution<float> gauss(0, 1);
  for (Eigen::Index i = 0; i < descriptors.rows(); ++i) {
    Eigen::VectorXf d(128);
    for (int k = 0; k < 128; ++k) d(k) = std::abs(gauss(rng));
    d *= 512 / d.norm();
    for (int k = 0; k < 128; ++k) {
      descriptors(i, k) = static_cast<uint8_t>(std::min(255.f, std::round(d(k))));
    }
  }
  db.WriteKeypoints(id, keypoints);
  db.WriteDescriptors(id, descriptors);
  return path;
}

// Three views of a scene where every SiftMatching option can matter:
// `n` features, their descriptors perturbed per view (so the ratio and
// distance tests refuse some), keypoints with 1 px of noise (so max_error
// decides inliers), every fifth keypoint moved at random (an outlier of the
// geometry), and 10 % of the features doubled with slightly different
// descriptors in the first view (so the cross check drops their one-way
// matches). The views are translated by (40 px, 15 px) with depth parallax,
// not one plane: a fundamental matrix, not a homography.
inline std::string MakeNoisyDatabase(const std::string& name, const int n = 400) {
  const std::string path = NewDatabasePath(name);
  colmap::Database db(path);
  const colmap::camera_t camera_id = WriteTestCamera(&db);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> x(40, 600), y(30, 450), depth(0.5f, 2.f);
  std::normal_distribution<float> gauss(0, 1);
  std::vector<Eigen::Vector3f> points(n);
  for (auto& p : points) p = {x(rng), y(rng), depth(rng)};
  std::vector<Eigen::VectorXf> base(n, Eigen::VectorXf(128));
  for (auto& d : base) {
    for (int k = 0; k < 128; ++k) d(k) = std::abs(gauss(rng));
  }
  const auto to_sift = [](Eigen::VectorXf d, uint8_t* row) {
    d = d.cwiseMax(0.f);
    d *= 512 / d.norm();
    for (int k = 0; k < 128; ++k) row[k] = static_cast<uint8_t>(std::min(255.f, std::round(d(k))));
  };
  const int num_doubled = n / 10;
  for (int v = 0; v < 3; ++v) {
    colmap::Image image;
    image.SetName("view" + std::to_string(v) + ".jpg");
    image.SetCameraId(camera_id);
    const colmap::image_t id = db.WriteImage(image);
    const int rows = n + (v == 0 ? num_doubled : 0);
    colmap::FeatureKeypoints keypoints;
    colmap::FeatureDescriptors descriptors(rows, 128);
    for (int i = 0; i < rows; ++i) {
      const int f = i < n ? i : i - n;
      const Eigen::Vector3f& p = points[f];
      float u = p.x() - 40.f * v / p.z() + gauss(rng);
      float w = p.y() - 15.f * v / p.z() + gauss(rng);
      if (i % 5 == 4) {
        u = x(rng);
        w = y(rng);
      }
      keypoints.emplace_back(u, w);
      Eigen::VectorXf d = base[f];
      for (int k = 0; k < 128; ++k) d(k) += (i < n ? 0.45f : 0.15f) * gauss(rng);
      to_sift(d, descriptors.row(i).data());
    }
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
