// The retrieval's FeatureSource over a COLMAP database: images that have
// descriptors, their largest-scale SIFT features as float rows.
#pragma once

#include <string>
#include <vector>

#include "base/database.h"
#include "retrieval/feature_source.h"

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
  const std::vector<std::string>& SkippedImages() const { return skipped_; }

 private:
  const colmap::Database* database_;
  std::vector<colmap::Image> images_;
  std::vector<std::string> skipped_;
};

}  // namespace colmap_ext
