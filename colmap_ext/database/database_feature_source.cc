#include "colmap_ext/database/database_feature_source.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/gps.h"
#include "feature/utils.h"
#include "util/math.h"

namespace colmap_ext {
namespace {

// The scale ranking sorts by these values; a NaN breaks the sort.
void CheckFinite(const colmap::FeatureKeypoints& keypoints,
                 const colmap::Image& image) {
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const colmap::FeatureKeypoint& k = keypoints[i];
    for (const float v : {k.x, k.y, k.a11, k.a12, k.a21, k.a22}) {
      if (!std::isfinite(v)) {
        throw std::runtime_error(
            "image '" + image.Name() + "' (image_id " +
            std::to_string(image.ImageId()) + "): keypoint " +
            std::to_string(i) + " is not finite; extract its features again "
            "(delete its rows from keypoints and descriptors, then run colmap "
            "feature_extractor) or remove the image");
      }
    }
  }
}

bool IsGpsPosition(const Eigen::Vector3d& p) {
  return std::abs(p.x()) <= 90 && std::abs(p.y()) <= 180 &&
         !(p.x() == 0 && p.y() == 0);
}

}  // namespace

DatabaseFeatureSource::DatabaseFeatureSource(const colmap::Database* database)
    : database_(database) {
  std::vector<colmap::Image> all = database_->ReadAllImages();
  std::sort(all.begin(), all.end(),
            [](const colmap::Image& a, const colmap::Image& b) {
              return a.ImageId() < b.ImageId();
            });
  for (colmap::Image& image : all) {
    if (database_->NumDescriptorsForImage(image.ImageId()) == 0) {
      skipped_.push_back(image.Name());
    } else {
      images_.push_back(std::move(image));
    }
  }
}

retrieval::FloatMatrix DatabaseFeatureSource::ReadTopScaleDescriptors(
    const int index, const int max_num_features) {
  const colmap::image_t image_id = images_.at(index).ImageId();
  colmap::FeatureDescriptors descriptors = database_->ReadDescriptors(image_id);
  const size_t num_keypoints = database_->NumKeypointsForImage(image_id);
  if (num_keypoints != static_cast<size_t>(descriptors.rows())) {
    throw std::runtime_error(
        "image " + images_[index].Name() + " has " +
        std::to_string(num_keypoints) + " keypoints but " +
        std::to_string(descriptors.rows()) +
        " descriptors; re-run colmap feature_extractor on it");
  }
  // The scales (keypoint shapes) are read only when there is a choice to
  // make: most images have no more than the features asked for, and the
  // keypoint blob is a fifth of the bytes read.
  if (descriptors.rows() > max_num_features) {
    colmap::FeatureKeypoints keypoints = database_->ReadKeypoints(image_id);
    CheckFinite(keypoints, images_[index]);
    colmap::ExtractTopScaleFeatures(&keypoints, &descriptors, max_num_features);
  }
  return descriptors.cast<float>();
}

std::vector<retrieval::PositionPrior> DatabaseFeatureSource::PositionPriors(
    const bool is_gps) const {
  std::vector<retrieval::PositionPrior> priors(images_.size());
  std::vector<size_t> with_prior;
  for (size_t i = 0; i < images_.size(); ++i) {
    const Eigen::Vector3d& p = images_[i].TvecPrior();
    if (p.allFinite() && (!is_gps || IsGpsPosition(p))) with_prior.push_back(i);
  }
  if (!is_gps) {
    for (const size_t i : with_prior) priors[i] = images_[i].TvecPrior();
    return priors;
  }
  if (with_prior.empty()) return priors;
  std::vector<double> lats, lons;
  for (const size_t i : with_prior) {
    lats.push_back(images_[i].TvecPrior().x());
    lons.push_back(images_[i].TvecPrior().y());
  }
  // The median, not the mean: a far outlier must not move the frame.
  // GPSTransform's ENU is relative to its first point: the origin goes first.
  const double lat0 = colmap::Median(lats), lon0 = colmap::Median(lons);
  std::vector<Eigen::Vector3d> ells = {Eigen::Vector3d(lat0, lon0, 0)};
  for (const size_t i : with_prior) ells.push_back(images_[i].TvecPrior());
  const colmap::GPSTransform gps(colmap::GPSTransform::WGS84);
  const std::vector<Eigen::Vector3d> enu = gps.EllToENU(ells, lat0, lon0);
  for (size_t k = 0; k < with_prior.size(); ++k) {
    priors[with_prior[k]] = enu[k + 1];
  }
  return priors;
}

retrieval::ImageIdPairs ToImageIds(const retrieval::ImageIndexPairs& pairs,
                                   const DatabaseFeatureSource& source) {
  retrieval::ImageIdPairs ids;
  ids.reserve(pairs.size());
  for (const auto& p : pairs) {
    ids.emplace_back(source.Image(p.first).ImageId(),
                     source.Image(p.second).ImageId());
  }
  return ids;
}

}  // namespace colmap_ext
