// Feature matching and geometric verification of given lists of image pairs
// through COLMAP's own SiftFeatureMatcher, as VocabTreeFeatureMatcher and
// ImagePairsFeatureMatcher do it (feature/matching.cc), in one transaction.
#pragma once

#include <functional>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include "base/database.h"
#include "feature/matching.h"
#include "feature/sift.h"
#include "retrieval/transitive_pairs.h"

namespace colmap_ext {

// Image-id pairs as retrieval names them (colmap::image_t is uint32_t).
using retrieval::ImageIdPairs;
static_assert(std::is_same_v<colmap::image_t, uint32_t>);

struct PairMatchingSummary {
  size_t num_pairs = 0;            // pairs asked for
  size_t num_already_matched = 0;  // skipped: matches and geometry existed
  size_t num_verified = 0;         // of all asked, >= min_num_inliers inliers
  bool interrupted = false;        // stopped; nothing was written
};

// Every pair of `database` (an open transaction's writes included) with
// >= min_num_inliers verified inliers.
std::vector<retrieval::VerifiedPair> ReadVerifiedPairs(
    const colmap::Database& database, int min_num_inliers);

// Rounds of matching that form one transaction on `database`: Commit() keeps
// them all; without it (stopped, an exception, or just destroyed) the
// database is closed with the transaction rolled back, exactly as it was, and
// must not be used afterwards.
class PairMatcher {
 public:
  // `stop` is polled between blocks of pairs.
  PairMatcher(const colmap::SiftMatchingOptions& options,
              colmap::Database* database, std::function<bool()> stop);
  ~PairMatcher();

  // Matches every pair not matched yet (in this or an earlier run), honouring
  // all SiftMatching.* options, and writes COLMAP's matches and two-view
  // geometries. After an interrupted round, only destroy the matcher.
  [[nodiscard]] PairMatchingSummary Match(const ImageIdPairs& pairs);

  void Commit();

 private:
  const colmap::SiftMatchingOptions options_;
  colmap::Database* database_;
  const std::function<bool()> stop_;
  std::unique_ptr<colmap::DatabaseTransaction> transaction_;
  std::unique_ptr<colmap::FeatureMatcherCache> cache_;
  std::unique_ptr<colmap::SiftFeatureMatcher> matcher_;
};

}  // namespace colmap_ext
