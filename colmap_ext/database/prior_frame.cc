#include "colmap_ext/database/prior_frame.h"

#include <cmath>

#include "base/gps.h"
#include "util/math.h"

namespace colmap_ext {
namespace {

bool IsGpsPosition(const Eigen::Vector3d& p) {
  return std::abs(p.x()) <= 90 && std::abs(p.y()) <= 180 &&
         !(p.x() == 0 && p.y() == 0);
}

}  // namespace

LocalPriors PriorsInLocalFrame(const std::vector<Eigen::Vector3d>& tvec_priors,
                               const bool is_gps) {
  LocalPriors local;
  local.positions.resize(tvec_priors.size());
  std::vector<size_t> with_prior;
  for (size_t i = 0; i < tvec_priors.size(); ++i) {
    const Eigen::Vector3d& p = tvec_priors[i];
    if (p.allFinite() && (!is_gps || IsGpsPosition(p))) with_prior.push_back(i);
  }
  if (!is_gps) {
    for (const size_t i : with_prior) local.positions[i] = tvec_priors[i];
    return local;
  }
  if (with_prior.empty()) return local;
  std::vector<double> lats, lons, heights;
  for (const size_t i : with_prior) {
    lats.push_back(tvec_priors[i].x());
    lons.push_back(tvec_priors[i].y());
    heights.push_back(tvec_priors[i].z());
  }
  GeoOrigin origin;
  origin.latitude = colmap::Median(lats);
  origin.longitude = colmap::Median(lons);
  origin.height = colmap::Median(heights);
  // GPSTransform's ENU is relative to its first point: the origin goes first.
  std::vector<Eigen::Vector3d> ells = {
      Eigen::Vector3d(origin.latitude, origin.longitude, origin.height)};
  for (const size_t i : with_prior) ells.push_back(tvec_priors[i]);
  const colmap::GPSTransform gps(colmap::GPSTransform::WGS84);
  const std::vector<Eigen::Vector3d> enu =
      gps.EllToENU(ells, origin.latitude, origin.longitude);
  for (size_t k = 0; k < with_prior.size(); ++k) {
    local.positions[with_prior[k]] = enu[k + 1];
  }
  local.origin = origin;
  return local;
}

Eigen::Vector3d LocalToGps(const Eigen::Vector3d& local, const GeoOrigin& origin) {
  const colmap::GPSTransform gps(colmap::GPSTransform::WGS84);
  return gps.ENUToEll({local}, origin.latitude, origin.longitude,
                      origin.height)[0];
}

}  // namespace colmap_ext
