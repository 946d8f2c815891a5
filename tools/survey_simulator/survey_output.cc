#include "tools/survey_simulator/survey_output.h"

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>

#include <FreeImage.h>
#include <exiv2/exiv2.hpp>

#include "base/gps.h"
#include "base/pose.h"
#include "base/reconstruction.h"
#include "util/bitmap.h"

namespace colmap_ext {
namespace simulator {

namespace {

// EXIF rational triple "d/1 m/1 s*1e4/1e4" of an angle in degrees.
std::string DegreesMinutesSeconds(double degrees) {
  degrees = std::abs(degrees);
  const long d = static_cast<long>(std::floor(degrees));
  const double minutes = (degrees - d) * 60;
  const long m = static_cast<long>(std::floor(minutes));
  const long s = std::lround((minutes - m) * 60 * 10000);
  std::ostringstream out;
  out << d << "/1 " << m << "/1 " << s << "/10000";
  return out.str();
}

}  // namespace

Eigen::Vector3d WorldToGps(const Eigen::Vector3d& world, const GeoOrigin& origin) {
  const colmap::GPSTransform gps(colmap::GPSTransform::WGS84);
  return gps.ENUToEll({world}, origin.latitude, origin.longitude, origin.altitude)[0];
}

void WriteJpeg(const RgbImage& image, const std::string& path, const int quality) {
  colmap::Bitmap bitmap;
  bitmap.Allocate(image.width, image.height, true);
  // FreeImage keeps the bottom row first and BGR byte order.
  for (int r = 0; r < image.height; ++r) {
    BYTE* line = FreeImage_GetScanLine(bitmap.Data(), image.height - 1 - r);
    const uint8_t* src = &image.rgb[3 * static_cast<size_t>(r) * image.width];
    for (int c = 0; c < image.width; ++c, line += 3, src += 3) {
      line[FI_RGBA_RED] = src[0];
      line[FI_RGBA_GREEN] = src[1];
      line[FI_RGBA_BLUE] = src[2];
    }
  }
  if (!bitmap.Write(path, FIF_JPEG, quality)) {
    throw std::runtime_error("cannot write " + path);
  }
}

std::vector<Eigen::Vector3d> GpsErrors(const std::vector<View>& views,
                                       const double std_dev, const int seed) {
  std::vector<Eigen::Vector3d> errors(views.size(), Eigen::Vector3d::Zero());
  if (std_dev <= 0) return errors;
  // Its own stream, so that the GPS error does not change the flight.
  std::mt19937 rng(static_cast<uint32_t>(seed) ^ 0x9e3779b9u);
  std::normal_distribution<double> noise(0, std_dev);
  std::map<std::pair<int, int>, Eigen::Vector3d> per_station;
  for (size_t i = 0; i < views.size(); ++i) {
    const auto station = std::make_pair(views[i].strip, views[i].station);
    auto it = per_station.find(station);
    if (it == per_station.end()) {
      const Eigen::Vector3d error(noise(rng), noise(rng), noise(rng));
      it = per_station.emplace(station, error).first;
    }
    errors[i] = it->second;
  }
  return errors;
}

void WriteExif(const std::string& path, const Eigen::Vector3d& gps_position,
               const CameraOptions& camera, const GeoOrigin& origin) {
  const Eigen::Vector3d gps = WorldToGps(gps_position, origin);
  auto image = Exiv2::ImageFactory::open(path);
  image->readMetadata();
  Exiv2::ExifData& exif = image->exifData();
  exif["Exif.Image.Make"] = "colmap_ext";
  exif["Exif.Image.Model"] = "survey_simulator";
  exif["Exif.Photo.FocalLengthIn35mmFilm"] = static_cast<uint16_t>(camera.focal_length_35mm);
  exif["Exif.Photo.PixelXDimension"] = static_cast<uint32_t>(camera.width);
  exif["Exif.Photo.PixelYDimension"] = static_cast<uint32_t>(camera.height);
  Exiv2::Value::AutoPtr version = Exiv2::Value::create(Exiv2::unsignedByte);
  version->read("2 3 0 0");
  exif.add(Exiv2::ExifKey("Exif.GPSInfo.GPSVersionID"), version.get());
  exif["Exif.GPSInfo.GPSLatitudeRef"] = gps(0) >= 0 ? "N" : "S";
  exif["Exif.GPSInfo.GPSLatitude"] = DegreesMinutesSeconds(gps(0));
  exif["Exif.GPSInfo.GPSLongitudeRef"] = gps(1) >= 0 ? "E" : "W";
  exif["Exif.GPSInfo.GPSLongitude"] = DegreesMinutesSeconds(gps(1));
  Exiv2::Value::AutoPtr altitude_ref = Exiv2::Value::create(Exiv2::unsignedByte);
  altitude_ref->read(gps(2) >= 0 ? "0" : "1");
  exif.add(Exiv2::ExifKey("Exif.GPSInfo.GPSAltitudeRef"), altitude_ref.get());
  exif["Exif.GPSInfo.GPSAltitude"] =
      Exiv2::URational(static_cast<uint32_t>(std::lround(std::abs(gps(2)) * 1000)), 1000);
  image->writeMetadata();
}

void WriteTruthModel(const std::vector<View>& views, const CameraOptions& camera,
                     const int num_rig_cameras, const std::string& directory) {
  colmap::Reconstruction model;
  for (int c = 0; c < num_rig_cameras; ++c) {
    model.AddCamera(camera.ToColmap(static_cast<colmap::camera_t>(c + 1)));
  }
  for (size_t i = 0; i < views.size(); ++i) {
    colmap::Image image;
    image.SetImageId(static_cast<colmap::image_t>(i + 1));
    image.SetName(views[i].name);
    image.SetCameraId(static_cast<colmap::camera_t>(views[i].rig_camera + 1));
    image.SetQvec(colmap::RotationMatrixToQuaternion(views[i].WorldToCameraRotation()));
    image.SetTvec(views[i].WorldToCameraTranslation());
    model.AddImage(image);
    model.RegisterImage(image.ImageId());
  }
  model.WriteText(directory);
}

void WritePairs(const std::vector<View>& views,
                const std::vector<std::pair<int, int>>& pairs, const std::string& path) {
  std::ofstream file(path);
  if (!file) throw std::runtime_error("cannot write " + path);
  for (const auto& [a, b] : pairs) {
    file << views[a].name << ' ' << views[b].name << '\n';
  }
}

}  // namespace simulator
}  // namespace colmap_ext
