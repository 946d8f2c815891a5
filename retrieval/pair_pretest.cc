#include "retrieval/pair_pretest.h"

#include "estimators/homography_matrix.h"
#include "feature/utils.h"
// GCC 12 sees Eigen members of COLMAP's RANSAC report as maybe uninitialized.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "optim/loransac.h"
#pragma GCC diagnostic pop
#include "util/logging.h"
#include "util/random.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool PretestOptions::Check() const {
  CHECK_OPTION_GT(num_features, 0);
  CHECK_OPTION_GE(min_num_inliers, 4);
  CHECK_OPTION_GT(max_error, 0);
  return true;
}

PretestFeatures SelectPretestFeatures(colmap::FeatureKeypoints keypoints,
                                      colmap::FeatureDescriptors descriptors,
                                      const int num_features) {
  CHECK_EQ(keypoints.size(), static_cast<size_t>(descriptors.rows()));
  CHECK_GT(num_features, 0);
  // COLMAP's own choice, as its matchers' and vocab tree's max_num_features.
  colmap::ExtractTopScaleFeatures(&keypoints, &descriptors,
                                  static_cast<size_t>(num_features));
  std::vector<Eigen::Vector2d> points;
  points.reserve(keypoints.size());
  for (const colmap::FeatureKeypoint& keypoint : keypoints) {
    points.emplace_back(keypoint.x, keypoint.y);
  }
  return {std::move(points), MatchableDescriptors(descriptors)};
}

int PretestInliers(const DescriptorMatchingOptions& matching,
                   const PretestOptions& options, const PretestFeatures& features1,
                   const PretestFeatures& features2, const unsigned seed) {
  const std::vector<std::pair<int, int>> matches = MatchDescriptorsExact(
      matching, features1.descriptors, features2.descriptors);
  if (matches.size() < colmap::HomographyMatrixEstimator::kMinNumSamples) return 0;
  std::vector<Eigen::Vector2d> points1, points2;
  points1.reserve(matches.size());
  points2.reserve(matches.size());
  for (const auto& [i1, i2] : matches) {
    points1.push_back(features1.points[i1]);
    points2.push_back(features2.points[i2]);
  }
  // COLMAP's two-view geometry settings, but a low a-priori inlier ratio:
  // a weak pair's few correct matches may be a small share of its matches.
  colmap::RANSACOptions ransac;
  ransac.max_error = options.max_error;
  ransac.confidence = 0.999;
  ransac.min_inlier_ratio = 0.05;
  ransac.max_num_trials = 10000;
  colmap::SetPRNGSeed(seed);
  colmap::LORANSAC<colmap::HomographyMatrixEstimator,
                   colmap::HomographyMatrixEstimator>
      estimator(ransac);
  const auto report = estimator.Estimate(points1, points2);
  return report.success ? static_cast<int>(report.support.num_inliers) : 0;
}

}  // namespace retrieval
}  // namespace colmap_ext
