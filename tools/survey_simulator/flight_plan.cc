#include "tools/survey_simulator/flight_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>

#include "util/logging.h"

namespace colmap_ext {
namespace simulator {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Rotation of rig camera `k` relative to the nadir camera, in its own frame:
// a tilt about the image x axis (forward / backward) or y axis (left / right).
Eigen::Matrix3d RigCameraTilt(const int k, const double tilt_deg) {
  const double t = tilt_deg * kDegToRad;
  switch (k) {
    case 1: return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()).matrix();
    case 2: return Eigen::AngleAxisd(-t, Eigen::Vector3d::UnitX()).matrix();
    case 3: return Eigen::AngleAxisd(-t, Eigen::Vector3d::UnitY()).matrix();
    case 4: return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitY()).matrix();
    default: return Eigen::Matrix3d::Identity();
  }
}

// Nadir camera flying in direction `d` (unit, horizontal): the top of the
// image points forward.
Eigen::Matrix3d NadirRotation(const Eigen::Vector3d& d) {
  Eigen::Matrix3d r;
  r.col(1) = -d;
  r.col(2) = -Eigen::Vector3d::UnitZ();
  r.col(0) = r.col(1).cross(r.col(2));
  return r;
}

std::string ViewName(const FlightPlanOptions& plan, int strip, int station,
                     int camera) {
  char buffer[64];
  if (plan.NumCameras() == 1) {
    std::snprintf(buffer, sizeof(buffer), "_%03d_%03d.jpg", strip, station);
  } else {
    std::snprintf(buffer, sizeof(buffer), "_%03d_%03d_c%d.jpg", strip, station,
                  camera);
  }
  return plan.prefix + buffer;
}

}  // namespace

double CameraOptions::FocalPixels() const {
  return focal_length_35mm / 35.0 * std::max(width, height);
}

colmap::Camera CameraOptions::ToColmap(const colmap::camera_t camera_id) const {
  colmap::Camera camera;
  camera.SetCameraId(camera_id);
  camera.InitializeWithName("SIMPLE_RADIAL", FocalPixels(), width, height);
  camera.Params()[3] = k1;
  return camera;
}

bool CameraOptions::Check() const {
  CHECK_OPTION_GT(width, 0);
  CHECK_OPTION_GT(height, 0);
  CHECK_OPTION_GT(focal_length_35mm, 0);
  CHECK_OPTION_GE(k1, -0.5);
  CHECK_OPTION_LE(k1, 0.5);
  return true;
}

bool FlightPlanOptions::Check() const {
  CHECK_OPTION_GT(num_strips, 0);
  CHECK_OPTION_GT(stations_per_strip, 0);
  CHECK_OPTION_GT(altitude, 0);
  CHECK_OPTION_GE(forward_overlap, 0);
  CHECK_OPTION_LE(forward_overlap, 0.95);
  CHECK_OPTION_GE(side_overlap, 0);
  CHECK_OPTION_LE(side_overlap, 0.95);
  CHECK_OPTION(rig == "nadir" || rig == "oblique");
  CHECK_OPTION(pattern == "grid" || pattern == "orbit");
  CHECK_OPTION_GT(orbit_radius, 0);
  CHECK_OPTION_GE(second_altitude, 0);
  CHECK_OPTION_GT(oblique_tilt_deg, 0);
  CHECK_OPTION_LE(oblique_tilt_deg, 60);
  CHECK_OPTION_GE(position_noise, 0);
  CHECK_OPTION_GE(attitude_noise_deg, 0);
  return true;
}

Eigen::Vector2d NadirFootprintSize(const FlightPlanOptions& plan,
                                   const CameraOptions& camera) {
  const double metres_per_pixel = plan.altitude / camera.FocalPixels();
  return {camera.width * metres_per_pixel, camera.height * metres_per_pixel};
}

namespace {

// A camera at `center` looking at `target`, the image's top up.
Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& center,
                               const Eigen::Vector3d& target) {
  Eigen::Matrix3d r;
  r.col(2) = (target - center).normalized();
  r.col(0) = r.col(2).cross(Eigen::Vector3d::UnitZ()).normalized();
  r.col(1) = r.col(2).cross(r.col(0));
  return r;
}

// The views of one flight; strips are numbered from `first_strip`.
std::vector<View> GridViews(const FlightPlanOptions& plan,
                            const CameraOptions& camera, int first_strip,
                            const Eigen::Vector3d& origin, std::mt19937* rng);

std::vector<View> OrbitViews(const FlightPlanOptions& plan, std::mt19937* rng) {
  std::normal_distribution<double> position(0, plan.position_noise);
  std::normal_distribution<double> angle(0, plan.attitude_noise_deg * kDegToRad);
  const Eigen::Vector3d target(plan.origin_x, plan.origin_y, 0);
  std::vector<View> views;
  for (int s = 0; s < plan.num_strips; ++s) {
    for (int k = 0; k < plan.stations_per_strip; ++k) {
      const double a = 2 * M_PI * k / plan.stations_per_strip;
      Eigen::Vector3d center =
          target + Eigen::Vector3d(plan.orbit_radius * std::cos(a),
                                   plan.orbit_radius * std::sin(a),
                                   plan.altitude * (1 + 0.25 * s));
      center += Eigen::Vector3d(position(*rng), position(*rng), position(*rng));
      const Eigen::Matrix3d attitude =
          (Eigen::AngleAxisd(angle(*rng), Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(angle(*rng), Eigen::Vector3d::UnitY()))
              .matrix();
      View view;
      view.name = ViewName(plan, s, k, 0);
      view.strip = s;
      view.station = k;
      view.rotation_to_world = attitude * LookAtRotation(center, target);
      view.center = center;
      views.push_back(view);
    }
  }
  return views;
}

}  // namespace

std::vector<View> MakeFlightPlan(const FlightPlanOptions& plan,
                                 const CameraOptions& camera) {
  CHECK(plan.Check() && camera.Check());
  std::mt19937 rng(plan.seed);
  if (plan.pattern == "orbit") return OrbitViews(plan, &rng);
  const Eigen::Vector3d origin(plan.origin_x, plan.origin_y, plan.altitude);
  std::vector<View> views = GridViews(plan, camera, 0, origin, &rng);
  if (plan.second_altitude <= 0) return views;
  // The second flight: centred on the first, strips and stations spaced by
  // its own footprint, so it covers the site with the same overlaps.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const View& v : views) centre += v.center;
  centre /= views.size();
  FlightPlanOptions high = plan;
  high.altitude = plan.second_altitude;
  const double scale = plan.altitude / plan.second_altitude;
  high.num_strips = std::max(1, static_cast<int>(std::lround(plan.num_strips * scale)));
  high.stations_per_strip =
      std::max(1, static_cast<int>(std::lround(plan.stations_per_strip * scale)));
  const Eigen::Vector2d footprint = NadirFootprintSize(high, camera);
  const double h = plan.heading_deg * kDegToRad;
  const Eigen::Vector3d forward(std::cos(h), std::sin(h), 0);
  const Eigen::Vector3d left(-std::sin(h), std::cos(h), 0);
  const Eigen::Vector3d start =
      Eigen::Vector3d(centre.x(), centre.y(), high.altitude) -
      0.5 * (high.stations_per_strip - 1) * (1 - high.forward_overlap) *
          footprint.y() * forward -
      0.5 * (high.num_strips - 1) * (1 - high.side_overlap) * footprint.x() * left;
  const std::vector<View> second =
      GridViews(high, camera, plan.num_strips, start, &rng);
  views.insert(views.end(), second.begin(), second.end());
  return views;
}

namespace {

std::vector<View> GridViews(const FlightPlanOptions& plan,
                            const CameraOptions& camera, const int first_strip,
                            const Eigen::Vector3d& origin, std::mt19937* rng_state) {
  const Eigen::Vector2d footprint = NadirFootprintSize(plan, camera);
  const double along_step = (1 - plan.forward_overlap) * footprint.y();
  const double across_step = (1 - plan.side_overlap) * footprint.x();
  const double h = plan.heading_deg * kDegToRad;
  const Eigen::Vector3d forward(std::cos(h), std::sin(h), 0);
  const Eigen::Vector3d left(-std::sin(h), std::cos(h), 0);
  std::mt19937& rng = *rng_state;
  std::normal_distribution<double> position(0, plan.position_noise);
  std::normal_distribution<double> angle(0, plan.attitude_noise_deg * kDegToRad);
  std::vector<View> views;
  for (int s = 0; s < plan.num_strips; ++s) {
    const bool back = s % 2 == 1;
    const Eigen::Vector3d direction = back ? -forward : forward;
    for (int k = 0; k < plan.stations_per_strip; ++k) {
      const int along = back ? plan.stations_per_strip - 1 - k : k;
      Eigen::Vector3d center =
          origin + along * along_step * forward + s * across_step * left;
      center += Eigen::Vector3d(position(rng), position(rng), position(rng));
      const Eigen::Matrix3d attitude =
          (Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ()))
              .matrix();
      const Eigen::Matrix3d body = attitude * NadirRotation(direction);
      for (int c = 0; c < plan.NumCameras(); ++c) {
        View view;
        view.name = ViewName(plan, first_strip + s, k, c);
        view.rig_camera = c;
        view.strip = first_strip + s;
        view.station = k;
        view.rotation_to_world = body * RigCameraTilt(c, plan.oblique_tilt_deg);
        view.center = center;
        views.push_back(view);
      }
    }
  }
  return views;
}

}  // namespace

}  // namespace simulator
}  // namespace colmap_ext
