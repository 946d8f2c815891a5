// What matches one block of image pairs: COLMAP's own SiftFeatureMatcher
// (colmap_matcher.h) or our exact BLAS matcher (exact_matcher.h). Both take
// every SiftMatching.* option and write COLMAP's matches and two-view
// geometries for the block in one transaction; PairMatcher (survey database)
// and ScratchMatcher (an MPI rank's scratch database) use either.
#pragma once

#include <memory>
#include <vector>

#include "base/database.h"
#include "estimators/two_view_geometry.h"
#include "feature/sift.h"
#include "retrieval/pair_pretest.h"
#include "retrieval/types.h"

namespace colmap_ext {

// How descriptors are matched: exact nearest neighbours by BLAS (ours; what
// COLMAP's brute-force matcher finds), or COLMAP 3.8's CPU matcher (FLANN
// kd-trees, approximate) for comparison.
enum class DescriptorMatcherType { kExact, kColmap };

struct BlockMatcherOptions {
  DescriptorMatcherType type = DescriptorMatcherType::kExact;
  // Images whose features the matcher keeps in memory, > 0: exact keeps
  // float descriptors, ~0.65 KB per feature (100 images of 10,000 features:
  // 650 MB); COLMAP's matcher its own cache of this size.
  int feature_cache_size = 100;
  // The geometric pretest a stage may ask for before each block's matching
  // (block_pretester.h; its max_error is SiftMatching.max_error's).
  retrieval::PretestOptions pretest;
  bool Check() const;
};

// What a block matcher writes for one pair.
struct MatchedPair {
  colmap::image_t image_id1 = 0, image_id2 = 0;
  colmap::FeatureMatches matches;
  colmap::TwoViewGeometry geometry;
};

// Writes pairs' matches and two-view geometries into `database`, replacing a
// pair's partial rows as COLMAP's matcher does (the caller holds the
// transaction).
void WriteMatchedPairs(const std::vector<MatchedPair>& pairs,
                       colmap::Database* database);

class BlockMatcher {
 public:
  virtual ~BlockMatcher() = default;
  // Matches and verifies `pairs` (all SiftMatching.* options) and writes
  // their matches and two-view geometries in one transaction, as COLMAP's
  // SiftFeatureMatcher::Match: self and repeated pairs skipped, pairs with
  // both results kept, pairs with matches but no geometry verified again.
  virtual void MatchInOneTransaction(const retrieval::ImageIdPairs& pairs) = 0;
};

// The matcher of `options.type` on `database`; it reads the database's
// cameras and images now, so images added later are unknown to it. Throws
// when the matcher cannot be set up.
std::unique_ptr<BlockMatcher> MakeBlockMatcher(
    const colmap::SiftMatchingOptions& sift_options,
    const BlockMatcherOptions& options, colmap::Database* database);

}  // namespace colmap_ext
