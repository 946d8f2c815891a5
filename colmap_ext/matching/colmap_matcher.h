// COLMAP's SiftFeatureMatcher with its FeatureMatcherCache on one database,
// set up as COLMAP's own matchers do (feature/matching.cc): the
// BlockMatcher of DescriptorMatcherType::kColmap.
#pragma once

#include <memory>

#include "base/database.h"
#include "colmap_ext/matching/block_matcher.h"
#include "feature/matching.h"
#include "feature/sift.h"
#include "retrieval/types.h"

namespace colmap_ext {

class ColmapMatcher : public BlockMatcher {
 public:
  // The cache of `cache_size` images reads the database's cameras and images
  // here, once. Throws when COLMAP's matcher cannot be set up.
  ColmapMatcher(const colmap::SiftMatchingOptions& options, int cache_size,
                colmap::Database* database);

  void MatchInOneTransaction(const retrieval::ImageIdPairs& pairs) override;

 private:
  colmap::Database* database_;
  // Declared after the cache it uses, so destroyed before it.
  std::unique_ptr<colmap::FeatureMatcherCache> cache_;
  std::unique_ptr<colmap::SiftFeatureMatcher> matcher_;
};

}  // namespace colmap_ext
