#include "colmap_ext/matching/colmap_matcher.h"

#include <stdexcept>

namespace colmap_ext {

ColmapMatcher::ColmapMatcher(const colmap::SiftMatchingOptions& options,
                             const int cache_size, colmap::Database* database)
    : database_(database),
      cache_(std::make_unique<colmap::FeatureMatcherCache>(cache_size, database)),
      matcher_(std::make_unique<colmap::SiftFeatureMatcher>(options, database,
                                                            cache_.get())) {
  if (!matcher_->Setup()) {
    throw std::runtime_error("COLMAP's feature matcher could not be set up");
  }
  cache_->Setup();
}

void ColmapMatcher::MatchInOneTransaction(const retrieval::ImageIdPairs& pairs) {
  colmap::DatabaseTransaction transaction(database_);
  matcher_->Match(pairs);
}

}  // namespace colmap_ext
