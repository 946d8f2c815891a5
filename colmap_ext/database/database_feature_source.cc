#include "colmap_ext/database/database_feature_source.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "colmap_ext/database/prior_frame.h"
#include "feature/utils.h"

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
  std::vector<Eigen::Vector3d> tvec_priors;
  tvec_priors.reserve(images_.size());
  for (const colmap::Image& image : images_) tvec_priors.push_back(image.TvecPrior());
  return PriorsInLocalFrame(tvec_priors, is_gps).positions;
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
