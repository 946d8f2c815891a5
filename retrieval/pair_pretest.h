// A cheap geometric test of a candidate pair before its full matching: the
// largest-scale features of the two images are matched exactly, as the full
// matching matches all of them (descriptor_matching.h), and a homography is
// fitted to those matches by COLMAP's LO-RANSAC. The pair passes with enough
// inliers. Pretesting a pair with 2,000 features of each image costs ~3 % of
// matching two images of 12,000.
//
// Wu's preemptive matching (3DV 2013) only counts the matches of the top 100
// features. On a real survey measured that count did not tell the weakest
// verified pairs (15-18 inliers in all) from pairs that fail: both have 0-15
// matches among the top 2,000. The homography's inliers among those matches
// do tell them apart (docs/benchmarks.md, "A geometric pretest").
#pragma once

#include <vector>

#include "feature/types.h"
#include "retrieval/descriptor_matching.h"

namespace colmap_ext {
namespace retrieval {

struct PretestOptions {
  // Largest-scale features of each image that are matched, > 0.
  int num_features = 2000;
  // Homography inliers a pair needs to pass, >= 4 (a homography's sample).
  int min_num_inliers = 7;
  // Largest transfer error of an inlier in pixels, > 0
  // (SiftMatching.max_error's default).
  double max_error = 4.0;

  [[nodiscard]] bool Check() const;
};

// One image's features as the pretest uses them.
struct PretestFeatures {
  std::vector<Eigen::Vector2d> points;
  MatchableDescriptors descriptors;
};

// The `num_features` features of largest scale, chosen by COLMAP's
// colmap::ExtractTopScaleFeatures (feature/utils.h; all of them when there
// are no more), which selects in place: pass freshly read features by value.
// `descriptors` has one row per keypoint.
PretestFeatures SelectPretestFeatures(colmap::FeatureKeypoints keypoints,
                                      colmap::FeatureDescriptors descriptors,
                                      int num_features);

// The homography inliers between the two images' pretest features; 0 with
// fewer than 4 matches. RANSAC draws from this thread's generator, seeded
// here by `seed`: the same pair gives the same count on any thread or rerun.
int PretestInliers(const DescriptorMatchingOptions& matching,
                   const PretestOptions& options, const PretestFeatures& features1,
                   const PretestFeatures& features2, unsigned seed);

}  // namespace retrieval
}  // namespace colmap_ext
