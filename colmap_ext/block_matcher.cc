#include "colmap_ext/block_matcher.h"

#include "colmap_ext/colmap_matcher.h"
#include "colmap_ext/exact_matcher.h"
#include "util/logging.h"

namespace colmap_ext {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool BlockMatcherOptions::Check() const {
  CHECK_OPTION_GT(feature_cache_size, 0);
  return true;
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
