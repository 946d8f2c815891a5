#include "colmap_ext/matching/block_matcher.h"

#include "colmap_ext/matching/colmap_matcher.h"
#include "colmap_ext/matching/exact_matcher.h"
#include "util/logging.h"

namespace colmap_ext {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

void WriteMatchedPairs(const std::vector<MatchedPair>& pairs,
                       colmap::Database* database) {
  for (const MatchedPair& pair : pairs) {
    // As COLMAP's matcher: a pair with only matches or only a geometry (of
    // an older run) is recomputed, its old rows replaced. Only then: any
    // Delete* makes COLMAP's Database VACUUM the whole file when closed.
    if (database->ExistsMatches(pair.image_id1, pair.image_id2)) {
      database->DeleteMatches(pair.image_id1, pair.image_id2);
    }
    if (database->ExistsInlierMatches(pair.image_id1, pair.image_id2)) {
      database->DeleteInlierMatches(pair.image_id1, pair.image_id2);
    }
    database->WriteMatches(pair.image_id1, pair.image_id2, pair.matches);
    database->WriteTwoViewGeometry(pair.image_id1, pair.image_id2,
                                   pair.geometry);
  }
}

bool BlockMatcherOptions::Check() const {
  CHECK_OPTION_GT(feature_cache_size, 0);
  return pretest.Check();
}

std::unique_ptr<BlockMatcher> MakeBlockMatcher(
    const colmap::SiftMatchingOptions& sift_options,
    const BlockMatcherOptions& options, colmap::Database* database) {
  CHECK(options.Check());
  if (options.type == DescriptorMatcherType::kColmap) {
    return std::make_unique<ColmapMatcher>(sift_options,
                                           options.feature_cache_size, database);
  }
  return std::make_unique<ExactMatcher>(sift_options, options.feature_cache_size,
                                        database);
}

}  // namespace colmap_ext
