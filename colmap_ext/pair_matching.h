// Feature matching and geometric verification of a given list of image
// pairs through COLMAP's own SiftFeatureMatcher, as VocabTreeFeatureMatcher
// and ImagePairsFeatureMatcher do it (feature/matching.cc).
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include "base/database.h"
#include "feature/sift.h"

namespace colmap_ext {

struct PairMatchingSummary {
  size_t num_pairs = 0;            // pairs asked for
  size_t num_already_matched = 0;  // skipped: matches and geometry existed
  size_t num_verified = 0;         // of all asked, >= min_num_inliers inliers
  bool interrupted = false;        // stopped; nothing was written
};

// Matches every pair not already matched, honouring all SiftMatching.*
// options, and writes COLMAP's matches and two-view geometries. All writes
// form one transaction: when `stop` returns true (polled between blocks) the
// database is closed with the transaction rolled back and the summary says
// interrupted; the caller must not use `database` afterwards.
[[nodiscard]] PairMatchingSummary MatchImagePairs(
    const colmap::SiftMatchingOptions& options,
    const std::vector<std::pair<colmap::image_t, colmap::image_t>>& pairs,
    colmap::Database* database, const std::function<bool()>& stop);

}  // namespace colmap_ext
