// Files a simulated survey is delivered as: JPEG images with EXIF (GPS
// position of the simulated camera, 35 mm focal length, make / model), the
// ground-truth poses as a COLMAP text model, and the ground-truth overlap
// pairs in the match-list format of `colmap matches_importer`.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "tools/survey_simulator/flight_plan.h"
#include "tools/survey_simulator/renderer.h"

namespace colmap_ext {
namespace simulator {

// Geodetic position (WGS84) of the world origin; x east, y north, z up.
struct GeoOrigin {
  double latitude = 47.3769;
  double longitude = 8.5417;
  double altitude = 400;
};

// WGS84 latitude, longitude (degrees) and ellipsoidal height (m) of a world
// point (COLMAP's GPSTransform).
Eigen::Vector3d WorldToGps(const Eigen::Vector3d& world, const GeoOrigin& origin);

void WriteJpeg(const RgbImage& image, const std::string& path, int quality);
// Adds the EXIF tags COLMAP's image reader uses to an existing JPEG file;
// the GPS tags give `gps_position` (world frame; the camera centre plus the
// receiver's error).
void WriteExif(const std::string& path, const Eigen::Vector3d& gps_position,
               const CameraOptions& camera, const GeoOrigin& origin);

// The receiver's error at each view: normal with `std_dev` metres per axis,
// one draw per station (a rig's cameras share one receiver); zero for 0.
std::vector<Eigen::Vector3d> GpsErrors(const std::vector<View>& views,
                                       double std_dev, int seed);

// cameras.txt (one SIMPLE_RADIAL camera per rig camera), images.txt (the
// poses), empty points3D.txt, into `directory`.
void WriteTruthModel(const std::vector<View>& views, const CameraOptions& camera,
                     int num_rig_cameras, const std::string& directory);
// One "name1 name2" line per pair.
void WritePairs(const std::vector<View>& views,
                const std::vector<std::pair<int, int>>& pairs, const std::string& path);

}  // namespace simulator
}  // namespace colmap_ext
