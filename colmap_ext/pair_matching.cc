#include "colmap_ext/pair_matching.h"

#include <algorithm>
#include <stdexcept>
#include <unordered_set>

#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

// Pairs per block: the granularity of progress output and of interruption.
constexpr size_t kBlockSize = 200;
// Images whose features the matcher cache holds.
constexpr size_t kCacheSize = 400;

ImageIdPairs PairsToMatch(const ImageIdPairs& pairs,
                          const colmap::Database& database) {
  ImageIdPairs todo;
  for (const auto& pair : pairs) {
    if (!database.ExistsMatches(pair.first, pair.second) ||
        !database.ExistsInlierMatches(pair.first, pair.second)) {
      todo.push_back(pair);
    }
  }
  return todo;
}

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

}  // namespace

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
                         colmap::Database* database, std::function<bool()> stop)
    : options_(options), database_(database), stop_(std::move(stop)) {
  // One transaction for every round: committed by Commit(), rolled back by
  // closing the connection otherwise (SQLite's documented behaviour).
  transaction_ = std::make_unique<colmap::DatabaseTransaction>(database_);
  cache_ = std::make_unique<colmap::FeatureMatcherCache>(kCacheSize, database_);
  matcher_ = std::make_unique<colmap::SiftFeatureMatcher>(options_, database_,
                                                          cache_.get());
  if (!matcher_->Setup()) {
    throw std::runtime_error("COLMAP's feature matcher could not be set up");
  }
  cache_->Setup();
}

PairMatcher::~PairMatcher() {
  matcher_.reset();
  cache_.reset();
  if (transaction_) {
    database_->Close();
    // Its destructor would commit on a closed database; the lock it holds
    // belongs to the connection that was just closed.
    transaction_.release();
  }
}

PairMatchingSummary PairMatcher::Match(const ImageIdPairs& pairs) {
  CHECK(transaction_) << "PairMatcher::Match after Commit";
  PairMatchingSummary summary;
  summary.num_pairs = pairs.size();
  const ImageIdPairs todo = PairsToMatch(pairs, *database_);
  summary.num_already_matched = pairs.size() - todo.size();
  const size_t num_blocks = (todo.size() + kBlockSize - 1) / kBlockSize;
  for (size_t b = 0; b < num_blocks; ++b) {
    if (stop_ && stop_()) {
      summary.interrupted = true;
      return summary;
    }
    colmap::Timer timer;
    timer.Start();
    std::cout << colmap::StringPrintf("Matching block [%d/%d]", b + 1,
                                      num_blocks)
              << std::flush;
    const auto first = todo.begin() + b * kBlockSize;
    const auto last = todo.begin() + std::min(todo.size(), (b + 1) * kBlockSize);
    matcher_->Match(ImageIdPairs(first, last));
    std::cout << colmap::StringPrintf(" in %.3fs", timer.ElapsedSeconds())
              << std::endl;
  }
  if (stop_ && stop_()) {
    summary.interrupted = true;
    return summary;
  }
  summary.num_verified =
      CountVerified(pairs, *database_, options_.min_num_inliers);
  return summary;
}

void PairMatcher::Commit() {
  matcher_.reset();
  cache_.reset();
  transaction_.reset();
}

}  // namespace colmap_ext
