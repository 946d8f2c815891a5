#include "colmap_ext/pair_matching.h"

#include <algorithm>
#include <stdexcept>
#include <unordered_set>

#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

// Images whose features the matcher cache holds.
constexpr size_t kCacheSize = 400;

size_t CountVerified(const ImageIdPairs& pairs, const colmap::Database& database,
                     const int min_num_inliers) {
  std::unordered_set<colmap::image_pair_t> verified;
  for (const auto& p : ReadVerifiedPairs(database, min_num_inliers)) {
    verified.insert(colmap::Database::ImagePairToPairId(p.image_id1, p.image_id2));
  }
  size_t count = 0;
  for (const auto& pair : pairs) {
    count += verified.count(
        colmap::Database::ImagePairToPairId(pair.first, pair.second));
  }
  return count;
}

ImageIdPairs DistinctPairs(const ImageIdPairs& pairs) {
  std::unordered_set<colmap::image_pair_t> seen;
  ImageIdPairs distinct;
  for (const auto& pair : pairs) {
    if (pair.first == pair.second) continue;
    if (seen.insert(colmap::Database::ImagePairToPairId(pair.first, pair.second))
            .second) {
      distinct.push_back(pair);
    }
  }
  return distinct;
}

// The pairs of `distinct` without COLMAP's matches or two-view geometry.
ImageIdPairs MissingPairs(const ImageIdPairs& distinct,
                          const colmap::Database& database) {
  ImageIdPairs missing;
  for (const auto& pair : distinct) {
    if (!database.ExistsMatches(pair.first, pair.second) ||
        !database.ExistsInlierMatches(pair.first, pair.second)) {
      missing.push_back(pair);
    }
  }
  return missing;
}

}  // namespace

// COLMAP ends a transaction with SQLITE3_EXEC, which only prints a failed
// COMMIT (a full disk, an I/O error) and goes on: check that it held.
void PairMatcher::CheckCommitted(const ImageIdPairs& block,
                                 const size_t num_committed) const {
  if (MissingPairs(block, *database_).empty()) return;
  throw std::runtime_error(
      "the database did not keep the last block of matches (see the SQLite "
      "error above: is the disk full?); the " + std::to_string(num_committed) +
      " pairs committed before it are kept. Mend the cause and run the same "
      "command again: it matches only the missing pairs.");
}

std::vector<retrieval::VerifiedPair> ReadVerifiedPairs(
    const colmap::Database& database, const int min_num_inliers) {
  ImageIdPairs pairs;
  std::vector<int> num_inliers;
  database.ReadTwoViewGeometryNumInliers(&pairs, &num_inliers);
  std::vector<retrieval::VerifiedPair> verified;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (num_inliers[i] >= min_num_inliers) {
      verified.push_back({pairs[i].first, pairs[i].second, num_inliers[i]});
    }
  }
  return verified;
}

PairMatcher::PairMatcher(const colmap::SiftMatchingOptions& options,
                         const int block_size, colmap::Database* database,
                         std::function<bool()> stop)
    : options_(options),
      block_size_(static_cast<size_t>(block_size)),
      database_(database),
      stop_(std::move(stop)) {
  CHECK_GT(block_size, 0);
  cache_ = std::make_unique<colmap::FeatureMatcherCache>(kCacheSize, database_);
  matcher_ = std::make_unique<colmap::SiftFeatureMatcher>(options_, database_,
                                                          cache_.get());
  if (!matcher_->Setup()) {
    throw std::runtime_error("COLMAP's feature matcher could not be set up");
  }
  cache_->Setup();
}

PairMatchingSummary PairMatcher::Match(const ImageIdPairs& pairs) {
  PairMatchingSummary summary;
  const ImageIdPairs distinct = DistinctPairs(pairs);
  summary.num_pairs = distinct.size();
  const ImageIdPairs todo = MissingPairs(distinct, *database_);
  summary.num_already_matched = distinct.size() - todo.size();
  const size_t num_blocks = (todo.size() + block_size_ - 1) / block_size_;
  for (size_t b = 0; b < num_blocks; ++b) {
    if (stop_ && stop_()) {
      summary.interrupted = true;
      break;
    }
    colmap::Timer timer;
    timer.Start();
    std::cout << colmap::StringPrintf("Matching block [%zu/%zu]", b + 1,
                                      num_blocks)
              << std::flush;
    const auto first = todo.begin() + b * block_size_;
    const auto last = todo.begin() + std::min(todo.size(), (b + 1) * block_size_);
    const ImageIdPairs block(first, last);
    {
      // As COLMAP's matchers: one transaction per block.
      colmap::DatabaseTransaction transaction(database_);
      matcher_->Match(block);
    }
    CheckCommitted(block, summary.num_matched);
    summary.num_matched += block.size();
    std::cout << colmap::StringPrintf(" in %.3fs", timer.ElapsedSeconds())
              << std::endl;
  }
  summary.num_verified =
      CountVerified(distinct, *database_, options_.min_num_inliers);
  return summary;
}

}  // namespace colmap_ext
