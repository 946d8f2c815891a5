// A small synthetic reconstruction for the parallel_sfm unit tests: nadir
// pinhole cameras on a grid over a plane of random points (with relief), each
// observation the exact projection.
#pragma once

#include <random>
#include <set>
#include <vector>

#include <Eigen/Geometry>

#include "base/pose.h"
#include "base/reconstruction.h"

namespace colmap_ext {
namespace parallel_sfm {
namespace testing {

class SyntheticScene {
 public:
  SyntheticScene(int rows, int cols, int num_points, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(-10, 10 + 20.0 * (cols - 1));
    std::uniform_real_distribution<double> uy(-10, 10 + 20.0 * (rows - 1));
    std::uniform_real_distribution<double> uz(-3, 3);
    for (int i = 0; i < num_points; ++i) points_.emplace_back(ux(rng), uy(rng), uz(rng));
    camera_.SetCameraId(1);
    camera_.InitializeWithName("PINHOLE", 500, 640, 480);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) centers_.emplace_back(20.0 * c, 20.0 * r, 40);
    }
    // Nadir: camera z = world -Z.
    rotation_ << 1, 0, 0, 0, -1, 0, 0, 0, -1;
    for (size_t i = 0; i < centers_.size(); ++i) {
      std::vector<Eigen::Vector2d> xy;
      std::vector<int> point_of_idx;
      for (size_t p = 0; p < points_.size(); ++p) {
        const Eigen::Vector3d x = rotation_ * (points_[p] - centers_[i]);
        const Eigen::Vector2d uv(500 * x(0) / x(2) + 320, 500 * x(1) / x(2) + 240);
        if (uv.x() >= 0 && uv.x() < 640 && uv.y() >= 0 && uv.y() < 480) {
          xy.push_back(uv);
          point_of_idx.push_back(static_cast<int>(p));
        }
      }
      observations_.push_back(xy);
      point_of_obs_.push_back(point_of_idx);
    }
  }

  int NumImages() const { return static_cast<int>(centers_.size()); }

  // The model seen by `images` (0-based), in the frame world -> `frame`
  // (x' = s R x + t): every point seen by >= 2 of them.
  colmap::Reconstruction Model(const std::set<int>& images,
                               const Eigen::Matrix3x4d& frame = Identity()) const {
    const double scale = frame.block<3, 3>(0, 0).col(0).norm();
    const Eigen::Matrix3d frame_rotation = frame.block<3, 3>(0, 0) / scale;
    colmap::Reconstruction model;
    model.AddCamera(camera_);
    for (const int i : images) {
      colmap::Image image;
      image.SetImageId(i + 1);
      image.SetName("image" + std::to_string(i));
      image.SetCameraId(1);
      // World->camera x_c = R (x - C); in the new frame x = R_f^T (x' - t) / s.
      const Eigen::Matrix3d r = rotation_ * frame_rotation.transpose();
      const Eigen::Vector3d center = frame * centers_[i].homogeneous();
      image.SetQvec(colmap::RotationMatrixToQuaternion(r));
      image.SetTvec(-r * center);
      image.SetPoints2D(observations_[i]);
      model.AddImage(image);
      model.RegisterImage(i + 1);
    }
    std::vector<colmap::Track> tracks(points_.size());
    for (const int i : images) {
      for (size_t idx = 0; idx < point_of_obs_[i].size(); ++idx) {
        tracks[point_of_obs_[i][idx]].AddElement(i + 1, idx);
      }
    }
    for (size_t p = 0; p < points_.size(); ++p) {
      if (tracks[p].Length() >= 2) {
        model.AddPoint3D(frame * points_[p].homogeneous(), tracks[p]);
      }
    }
    return model;
  }

  // World points seen by >= 2 of `images`.
  size_t NumPointsSeenTwice(const std::set<int>& images) const {
    std::vector<int> count(points_.size(), 0);
    for (const int i : images) for (int p : point_of_obs_[i]) ++count[p];
    size_t n = 0;
    for (int c : count) n += c >= 2;
    return n;
  }

  static Eigen::Matrix3x4d Identity() {
    Eigen::Matrix3x4d m = Eigen::Matrix3x4d::Zero();
    m.block<3, 3>(0, 0).setIdentity();
    return m;
  }

 private:
  colmap::Camera camera_;
  Eigen::Matrix3d rotation_;
  std::vector<Eigen::Vector3d> points_, centers_;
  std::vector<std::vector<Eigen::Vector2d>> observations_;
  std::vector<std::vector<int>> point_of_obs_;
};

}  // namespace testing
}  // namespace parallel_sfm
}  // namespace colmap_ext
