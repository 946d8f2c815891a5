// The retrieval's FeatureSource over a COLMAP database: images that have
// descriptors, their largest-scale SIFT features as float rows.
#pragma once

#include <string>
#include <vector>

#include "base/database.h"
#include "retrieval/feature_source.h"
#include "retrieval/pair_retriever.h"
#include "retrieval/position_priors.h"
#include "retrieval/types.h"

namespace colmap_ext {

class DatabaseFeatureSource : public retrieval::FeatureSource {
 public:
  // Images of `database` with descriptors, in image-id order; the others are
  // listed in SkippedImages().
  explicit DatabaseFeatureSource(const colmap::Database* database);

  int NumImages() const override { return static_cast<int>(images_.size()); }

  // Scale from each keypoint's affine shape (colmap::FeatureKeypoint::
  // ComputeScale), selection by colmap::ExtractTopScaleFeatures. Throws
  // std::runtime_error when keypoints and descriptors disagree in number.
  retrieval::FloatMatrix ReadTopScaleDescriptors(int index,
                                                 int max_num_features) override;

  const colmap::Image& Image(int index) const { return images_.at(index); }

  // Each image's position prior (the images table's prior_tx, ty, tz) in a
  // local metric frame. is_gps: WGS84 latitude, longitude (degrees) and
  // height, as feature_extractor stores EXIF GPS, converted to east-north-up
  // metres about the priors' median (COLMAP's GPSTransform); otherwise
  // already metres. Empty where there is none (NULL, or lat/lon out of range).
  std::vector<retrieval::PositionPrior> PositionPriors(bool is_gps) const;
  const std::vector<std::string>& SkippedImages() const { return skipped_; }

 private:
  const colmap::Database* database_;
  std::vector<colmap::Image> images_;
  std::vector<std::string> skipped_;
};

// `pairs` of `source`'s image indices as pairs of COLMAP image ids.
retrieval::ImageIdPairs ToImageIds(const retrieval::ImageIndexPairs& pairs,
                                   const DatabaseFeatureSource& source);

}  // namespace colmap_ext
