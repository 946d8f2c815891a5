// The images' position priors as COLMAP stores them (images.prior_tx, ty,
// tz; feature_extractor writes EXIF GPS there as WGS84 latitude, longitude
// in degrees and height in metres) in a local metric frame: east-north-up
// metres about a stated origin (COLMAP's GPSTransform), or the values as
// they are when they are not GPS.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

// COLMAP's std::vector specialisations for Eigen types come before any use.
#include "util/alignment.h"
#include "retrieval/position_priors.h"

namespace colmap_ext {

// WGS84 latitude, longitude (degrees) and height (m, as the priors give it)
// of a local frame's origin.
struct GeoOrigin {
  double latitude = 0, longitude = 0, height = 0;
};

struct LocalPriors {
  // One per input prior: in the local frame, or none (NULL, not finite, or
  // with is_gps a latitude / longitude out of range or 0, 0).
  std::vector<retrieval::PositionPrior> positions;
  // With is_gps and any prior: the origin, at the median latitude, longitude
  // and height of the priors (a far outlier does not move it).
  std::optional<GeoOrigin> origin;
};

LocalPriors PriorsInLocalFrame(const std::vector<Eigen::Vector3d>& tvec_priors,
                               bool is_gps);

// East-north-up metres about `origin` to WGS84 latitude, longitude, height.
Eigen::Vector3d LocalToGps(const Eigen::Vector3d& local, const GeoOrigin& origin);

}  // namespace colmap_ext
