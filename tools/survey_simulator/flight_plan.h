// Flight geometry of a simulated UAV survey: the camera (pinhole with
// optional radial distortion, COLMAP's SIMPLE_RADIAL), a lawn-mower flight
// plan with forward / side overlap, and a nadir camera or a five-camera
// oblique rig (nadir + four tilted forward, backward, left and right).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "base/camera.h"

namespace colmap_ext {
namespace simulator {

struct CameraOptions {
  // Image size in pixels, > 0.
  int width = 1024;
  int height = 768;
  // 35 mm-equivalent focal length (mm), as written to EXIF; the focal length
  // in pixels is the one COLMAP derives from it: f35 / 35 * max(width, height).
  int focal_length_35mm = 31;
  // Radial distortion k of COLMAP's SIMPLE_RADIAL model, in [-0.5, 0.5].
  double k1 = 0;

  double FocalPixels() const;
  // The camera as COLMAP models it (SIMPLE_RADIAL), with the given id.
  colmap::Camera ToColmap(colmap::camera_t camera_id) const;
  [[nodiscard]] bool Check() const;
};

struct FlightPlanOptions {
  // Flight lines (strips) and camera stations per strip, > 0.
  int num_strips = 4;
  int stations_per_strip = 10;
  // Height of the cameras above the reference ground z = 0 (m), > 0.
  double altitude = 100;
  // Overlap of consecutive nadir footprints along a strip / between strips
  // on flat ground, in [0, 0.95].
  double forward_overlap = 0.8;
  double side_overlap = 0.7;
  // Direction of the first strip, degrees counter-clockwise from east.
  double heading_deg = 0;
  // World position (m) of the first station; surveys far apart share no view.
  double origin_x = 0;
  double origin_y = 0;
  // "grid" (lawn-mower strips) or "orbit" (each strip a circle of
  // stations_per_strip stations, orbit_radius around the first station's
  // ground point, the cameras aimed at it; strip s flies at altitude x
  // (1 + 0.25 s)).
  std::string pattern = "grid";
  // Orbit radius (m), > 0.
  double orbit_radius = 80;
  // > 0: a second grid flight over the same site at this height (m), its
  // strips numbered after the first's and spaced by its own footprint.
  double second_altitude = 0;
  // "nadir" (one camera) or "oblique" (nadir + 4 cameras tilted by
  // oblique_tilt_deg forward, backward, left and right).
  std::string rig = "nadir";
  // Tilt of the oblique cameras from nadir, degrees in (0, 60].
  double oblique_tilt_deg = 45;
  // Standard deviations of the station position (m, each axis) and of the
  // attitude (degrees, each axis) around the plan, >= 0.
  double position_noise = 0.5;
  double attitude_noise_deg = 1.0;
  // Seed of the noise.
  int seed = 1;
  // Image names are PREFIX_SSS_III.jpg (nadir) or PREFIX_SSS_III_cK.jpg.
  std::string prefix = "img";

  int NumCameras() const { return rig == "oblique" ? 5 : 1; }
  [[nodiscard]] bool Check() const;
};

// One image of the survey.
struct View {
  std::string name;
  int rig_camera = 0;  // 0 = nadir, 1..4 = forward, backward, left, right
  int strip = 0;
  int station = 0;
  // Camera-to-world rotation (columns: image x, image y, viewing direction)
  // and projection centre, in the world frame (x east, y north, z up, m).
  Eigen::Matrix3d rotation_to_world;
  Eigen::Vector3d center;

  // COLMAP's pose convention: x_cam = R * x_world + t.
  Eigen::Matrix3d WorldToCameraRotation() const {
    return rotation_to_world.transpose();
  }
  Eigen::Vector3d WorldToCameraTranslation() const {
    return -(rotation_to_world.transpose() * center);
  }
  Eigen::Vector3d ViewingDirection() const { return rotation_to_world.col(2); }
};

// The views of the plan, strip by strip (lawn-mower: odd strips fly back),
// every rig camera of a station after each other.
std::vector<View> MakeFlightPlan(const FlightPlanOptions& plan,
                                 const CameraOptions& camera);

// Size (m) of a nadir footprint on flat ground at the plan's altitude:
// across track (image width) and along track (image height).
Eigen::Vector2d NadirFootprintSize(const FlightPlanOptions& plan,
                                   const CameraOptions& camera);

}  // namespace simulator
}  // namespace colmap_ext
