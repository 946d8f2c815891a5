#include "colmap_ext/pair_matching.h"

#include <algorithm>
#include <memory>
#include <unordered_set>

#include "feature/matching.h"
#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

// Pairs per block: the granularity of progress output and of interruption.
constexpr size_t kBlockSize = 200;
// Images whose features the matcher cache holds.
constexpr size_t kCacheSize = 400;

using ImageIdPairs = std::vector<std::pair<colmap::image_t, colmap::image_t>>;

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
  ImageIdPairs all_pairs;
  std::vector<int> num_inliers;
  database.ReadTwoViewGeometryNumInliers(&all_pairs, &num_inliers);
  std::unordered_set<colmap::image_pair_t> verified;
  for (size_t i = 0; i < all_pairs.size(); ++i) {
    if (num_inliers[i] >= min_num_inliers) {
      verified.insert(colmap::Database::ImagePairToPairId(all_pairs[i].first,
                                                          all_pairs[i].second));
    }
  }
  size_t count = 0;
  for (const auto& pair : pairs) {
    count += verified.count(
        colmap::Database::ImagePairToPairId(pair.first, pair.second));
  }
  return count;
}

// Returns false when stopped.
bool MatchInBlocks(const colmap::SiftMatchingOptions& options,
                   const ImageIdPairs& todo, colmap::Database* database,
                   const std::function<bool()>& stop) {
  colmap::FeatureMatcherCache cache(kCacheSize, database);
  colmap::SiftFeatureMatcher matcher(options, database, &cache);
  if (!matcher.Setup()) {
    throw std::runtime_error("COLMAP's feature matcher could not be set up");
  }
  cache.Setup();
  const size_t num_blocks = (todo.size() + kBlockSize - 1) / kBlockSize;
  for (size_t b = 0; b < num_blocks; ++b) {
    if (stop && stop()) {
      return false;
    }
    colmap::Timer timer;
    timer.Start();
    std::cout << colmap::StringPrintf("Matching block [%d/%d]", b + 1,
                                      num_blocks)
              << std::flush;
    const auto first = todo.begin() + b * kBlockSize;
    const auto last = todo.begin() + std::min(todo.size(), (b + 1) * kBlockSize);
    matcher.Match(ImageIdPairs(first, last));
    std::cout << colmap::StringPrintf(" in %.3fs", timer.ElapsedSeconds())
              << std::endl;
  }
  return !(stop && stop());
}

}  // namespace

PairMatchingSummary MatchImagePairs(const colmap::SiftMatchingOptions& options,
                                    const ImageIdPairs& pairs,
                                    colmap::Database* database,
                                    const std::function<bool()>& stop) {
  PairMatchingSummary summary;
  summary.num_pairs = pairs.size();
  const ImageIdPairs todo = PairsToMatch(pairs, *database);
  summary.num_already_matched = pairs.size() - todo.size();
  // One transaction for the whole run: committed on success, rolled back by
  // closing the connection when stopped (SQLite's documented behaviour).
  auto transaction = std::make_unique<colmap::DatabaseTransaction>(database);
  if (!MatchInBlocks(options, todo, database, stop)) {
    database->Close();
    // Its destructor would commit on a closed database; the lock it holds
    // belongs to the connection that was just closed.
    transaction.release();
    summary.interrupted = true;
    return summary;
  }
  transaction.reset();
  summary.num_verified =
      CountVerified(pairs, *database, options.min_num_inliers);
  return summary;
}

}  // namespace colmap_ext
