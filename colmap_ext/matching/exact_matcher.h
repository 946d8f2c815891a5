// The BlockMatcher of DescriptorMatcherType::kExact: each pair's
// descriptors matched exactly (retrieval/descriptor_matching.h: AVX-512 VNNI
// integer products where the CPU has them, else BLAS sgemm;
// COLMAP's FLANN kd-trees were 95 % of a pair's time, docs/benchmarks.md),
// then COLMAP's own two-view geometry verification and, when asked, COLMAP's
// guided matching, with the settings COLMAP's TwoViewGeometryVerifier uses.
// One task per pair on SiftMatching.num_threads threads; each image's
// features are read and converted once into a bounded cache shared by them.
#pragma once

#include <memory>
#include <mutex>
#include <optional>

#include "base/database.h"
#include "colmap_ext/matching/block_matcher.h"
#include "estimators/two_view_geometry.h"
#include "feature/sift.h"
#include "retrieval/descriptor_matching.h"
#include "util/cache.h"
#include "util/threading.h"

namespace colmap_ext {

class ExactMatcher : public BlockMatcher {
 public:
  ExactMatcher(const colmap::SiftMatchingOptions& options, int cache_size,
               colmap::Database* database);

  void MatchInOneTransaction(const retrieval::ImageIdPairs& pairs) override;

  // What one image brings to its pairs.
  struct Features {
    colmap::Camera camera;
    std::vector<Eigen::Vector2d> points;
    std::optional<retrieval::MatchableDescriptors> descriptors;
    // Kept for guided matching only (COLMAP's, on uint8 descriptors).
    colmap::FeatureKeypoints keypoints;
    colmap::FeatureDescriptors raw_descriptors;
  };

 private:
  struct PairResult;
  std::shared_ptr<const Features> Get(colmap::image_t image_id);
  // Matches (unless `verify_only`: the stored matches) and verifies `pair`.
  void MatchAndVerify(bool verify_only, MatchedPair* pair);

  const colmap::SiftMatchingOptions options_;
  const retrieval::DescriptorMatchingOptions matching_options_;
  const colmap::TwoViewGeometry::Options geometry_options_;
  colmap::Database* database_;
  std::mutex cache_mutex_;  // the cache and database reads
  colmap::LRUCache<colmap::image_t, std::shared_ptr<const Features>> cache_;
  colmap::ThreadPool pool_;
};

// The descriptor matching settings of SiftMatching options (max_ratio,
// max_distance, cross_check).
retrieval::DescriptorMatchingOptions DescriptorOptions(
    const colmap::SiftMatchingOptions& options);

// The two-view geometry settings COLMAP's TwoViewGeometryVerifier derives
// from SiftMatching options (feature/matching.cc).
colmap::TwoViewGeometry::Options TwoViewGeometryOptions(
    const colmap::SiftMatchingOptions& options);

}  // namespace colmap_ext
