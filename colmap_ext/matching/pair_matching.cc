#include "colmap_ext/matching/pair_matching.h"

#include <algorithm>
#include <stdexcept>
#include <unordered_set>

#include "common/progress.h"
#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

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

// A block's pretest in its progress line ("" without one).
std::string PretestText(const std::optional<BlockPretester::Untested>& pretest,
                        const size_t num_pairs, const size_t num_failed) {
  if (!pretest) return "";
  return colmap::StringPrintf(" (pretest: %zu of %zu pass)",
                              num_pairs - num_failed, num_pairs);
}

}  // namespace

ImageIdPairs Without(const ImageIdPairs& pairs, const ImageIdPairs& removed) {
  std::unordered_set<colmap::image_pair_t> ids;
  for (const auto& [a, b] : removed) {
    ids.insert(colmap::Database::ImagePairToPairId(a, b));
  }
  ImageIdPairs kept;
  for (const auto& pair : pairs) {
    if (!ids.count(colmap::Database::ImagePairToPairId(pair.first, pair.second))) {
      kept.push_back(pair);
    }
  }
  return kept;
}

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
                         const BlockMatcherOptions& matcher,
                         const int block_size, colmap::Database* database,
                         StopCallback stop,
                         MpiJobScheduler* scheduler,
                         MatchingJobMaker* job_maker)
    : options_(options),
      block_size_(static_cast<size_t>(block_size)),
      database_(database),
      stop_(std::move(stop)),
      scheduler_(scheduler),
      job_maker_(job_maker),
      matcher_options_(matcher) {
  CHECK_GT(block_size, 0);
  CHECK_EQ(scheduler_ == nullptr, job_maker_ == nullptr);
  if (!scheduler_) matcher_ = MakeBlockMatcher(options_, matcher, database_);
}

PairMatchingSummary PairMatcher::Match(
    const ImageIdPairs& pairs, const std::optional<BlockPretester::Untested> pretest,
    ImageIdPairs* failed) {
  PairMatchingSummary summary;
  const ImageIdPairs distinct = DistinctPairs(pairs);
  const ImageIdPairs todo = MissingPairs(distinct, *database_);
  summary.num_already_matched = distinct.size() - todo.size();
  if (pretest) {
    summary.pretest.emplace();
    summary.pretest->num_pairs = distinct.size();
  }
  std::vector<ImageIdPairs> blocks;
  for (size_t first = 0; first < todo.size(); first += block_size_) {
    const size_t last = std::min(todo.size(), first + block_size_);
    blocks.emplace_back(todo.begin() + first, todo.begin() + last);
  }
  ImageIdPairs rejected;
  summary.interrupted =
      scheduler_ ? !MatchOnRanks(blocks, pretest, &summary, &rejected)
                 : !MatchHere(blocks, pretest, &summary, &rejected);
  const ImageIdPairs asked = Without(distinct, rejected);
  summary.num_pairs = asked.size();
  if (summary.pretest) {
    summary.pretest->num_passed = summary.num_already_matched +
                                  summary.num_matched;
    if (!summary.interrupted) {
      CHECK_EQ(summary.pretest->num_passed, asked.size());
    }
  }
  summary.num_verified = CountVerified(asked, *database_, options_.min_num_inliers);
  if (failed) failed->insert(failed->end(), rejected.begin(), rejected.end());
  return summary;
}

bool PairMatcher::MatchHere(const std::vector<ImageIdPairs>& blocks,
                            const std::optional<BlockPretester::Untested> pretest,
                            PairMatchingSummary* summary, ImageIdPairs* failed) {
  if (pretest && !pretester_) {
    pretester_ = std::make_unique<BlockPretester>(
        options_, matcher_options_.pretest, matcher_options_.feature_cache_size,
        database_, stop_);
  }
  colmap::Timer run_timer;
  run_timer.Start();
  for (size_t b = 0; b < blocks.size(); ++b) {
    if (stop_ && stop_()) return false;
    colmap::Timer timer;
    timer.Start();
    std::cout << colmap::StringPrintf("Matching block [%zu/%zu]", b + 1,
                                      blocks.size())
              << std::flush;
    ImageIdPairs to_match = blocks[b];
    ImageIdPairs block_failed;
    if (pretest) {
      PretestFigures figures;
      to_match = pretester_->Filter(blocks[b], &figures, *pretest, &block_failed);
      summary->pretest->num_tested += figures.num_tested;
      summary->pretest->seconds += figures.seconds;
      if (figures.interrupted) {
        std::cout << " interrupted in its pretest; not written" << std::endl;
        summary->pretest->interrupted = true;
        return false;
      }
      failed->insert(failed->end(), block_failed.begin(), block_failed.end());
    }
    // As COLMAP's matchers: one transaction per block.
    if (!to_match.empty()) matcher_->MatchInOneTransaction(to_match);
    CheckCommitted(to_match, summary->num_matched);
    summary->num_matched += to_match.size();
    summary->blocks_per_rank.resize(1);
    ++summary->blocks_per_rank[0];
    std::cout << colmap::StringPrintf(" in %.3fs%s; ", timer.ElapsedSeconds(),
                                      PretestText(pretest, blocks[b].size(),
                                                  block_failed.size())
                                          .c_str())
              << ProgressText(b + 1, blocks.size(), run_timer.ElapsedSeconds())
              << std::endl;
  }
  return true;
}

// Blocks go to the ranks in order, each to the next free one; each result is
// committed in one transaction as it arrives (in the order they finish).
bool PairMatcher::MatchOnRanks(const std::vector<ImageIdPairs>& blocks,
                               const std::optional<BlockPretester::Untested> pretest,
                               PairMatchingSummary* summary, ImageIdPairs* failed) {
  const auto make = [&](const int b, const int rank) {
    return job_maker_->Make(blocks[b], &held_[rank], pretest);
  };
  size_t num_done = 0;
  colmap::Timer run_timer;
  run_timer.Start();
  const auto commit = [&](const int b, const std::string& result,
                          const int rank) {
    const MatchedBlock block = DecodeMatchedBlock(result);
    const ImageIdPairs matched = Without(blocks[b], block.failed);
    if (block.pairs.size() != matched.size() ||
        matched.size() + block.failed.size() != blocks[b].size() ||
        (!pretest && !block.failed.empty())) {
      throw std::runtime_error("rank " + std::to_string(rank) +
                               " returned a block of the wrong size");
    }
    {
      colmap::DatabaseTransaction transaction(database_);
      WriteMatchedPairs(block.pairs, database_);
    }
    CheckCommitted(matched, summary->num_matched);
    summary->num_matched += matched.size();
    if (pretest) {
      summary->pretest->num_tested += block.num_tested;
      summary->pretest->seconds += block.pretest_seconds;
      failed->insert(failed->end(), block.failed.begin(), block.failed.end());
    }
    auto& per_rank = summary->blocks_per_rank;
    if (per_rank.size() <= static_cast<size_t>(rank)) per_rank.resize(rank + 1);
    ++per_rank[rank];
    ++num_done;
    std::cout << colmap::StringPrintf(
                     "Matching block [%zu/%zu] (block %d on rank %d) in %.3fs%s; ",
                     num_done, blocks.size(), b + 1, rank, block.seconds,
                     PretestText(pretest, blocks[b].size(), block.failed.size())
                         .c_str())
              << ProgressText(num_done, blocks.size(), run_timer.ElapsedSeconds())
              << std::endl;
  };
  const bool finished =
      scheduler_->Run(static_cast<int>(blocks.size()), make, commit, stop_);
  const MpiJobStats& stats = scheduler_->Stats();
  std::cout << colmap::StringPrintf(
                   "MPI: %zu blocks, %.1f MB sent to the other ranks, %.1f MB "
                   "back (%.1f KB per matched pair); rank 0 busy %.1fs of %.1fs",
                   stats.num_jobs, stats.bytes_sent / 1e6,
                   stats.bytes_received / 1e6,
                   (stats.bytes_sent + stats.bytes_received) / 1e3 /
                       std::max<size_t>(1, summary->num_matched),
                   stats.busy_seconds, stats.seconds)
            << std::endl;
  return finished;
}

}  // namespace colmap_ext
