// Feature matching and geometric verification of given lists of image pairs
// through COLMAP's own SiftFeatureMatcher, as VocabTreeFeatureMatcher and
// ImagePairsFeatureMatcher do it (feature/matching.cc): block by block, each
// block's matches and two-view geometries committed in one transaction, so an
// interrupted or killed run keeps every finished block and a rerun matches
// only the pairs that are still missing. A stage may ask for the geometric
// pretest (block_pretester.h) of each block, run just before its matching
// where the block is matched: on this process or on the block's MPI rank.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <type_traits>
#include <utility>
#include <string>
#include <vector>

#include "base/database.h"
#include "colmap_ext/matching/block_matcher.h"
#include "colmap_ext/mpi/mpi_jobs.h"
#include "colmap_ext/matching/block_pretester.h"
#include "colmap_ext/mpi/scratch_matcher.h"
#include "common/stop.h"
#include "feature/matching.h"
#include "feature/sift.h"
#include "retrieval/types.h"

namespace colmap_ext {

// Image-id pairs as retrieval names them (colmap::image_t is uint32_t).
using retrieval::ImageIdPairs;
static_assert(std::is_same_v<colmap::image_t, uint32_t>);

struct PairMatchingSummary {
  // Distinct pairs asked for, less those that failed the pretest.
  size_t num_pairs = 0;
  size_t num_already_matched = 0;  // skipped: matches and geometry existed
  size_t num_matched = 0;          // matched and committed by this call
  size_t num_verified = 0;         // of num_pairs, >= min_num_inliers inliers
  bool interrupted = false;        // stopped; the blocks not finished not written
  std::vector<size_t> blocks_per_rank;  // blocks matched by each MPI rank
  // With a pretest: its figures over the blocks (candidates: the distinct
  // pairs asked for; seconds: summed over the blocks, wherever they ran).
  std::optional<PretestFigures> pretest;
};

// `pairs` without those of `removed` (in either order), in their order.
ImageIdPairs Without(const ImageIdPairs& pairs, const ImageIdPairs& removed);

// Every pair of `database` with >= min_num_inliers verified inliers.
std::vector<retrieval::VerifiedPair> ReadVerifiedPairs(
    const colmap::Database& database, int min_num_inliers);

class PairMatcher {
 public:
  // `block_size` pairs are matched and committed at a time; `stop` is polled
  // between blocks. With a `scheduler` (a distributed run, rank 0) the
  // blocks are matched on the MPI ranks (scratch_matcher.h) and committed
  // here as they come back; else by the `matcher` kind on `database`.
  PairMatcher(const colmap::SiftMatchingOptions& options,
              const BlockMatcherOptions& matcher, int block_size,
              colmap::Database* database, StopCallback stop,
              MpiJobScheduler* scheduler = nullptr,
              MatchingJobMaker* job_maker = nullptr);

  // Matches every pair not matched yet (in this or an earlier run), honouring
  // all SiftMatching.* options, and commits COLMAP's matches and two-view
  // geometries one block at a time. With `pretest`, each block is pretested
  // first (BlockPretester::Filter, with `pretest` untested) and only the
  // pairs that pass are matched; `failed`, if given, gets the others. When
  // `stop` fires it returns after the current block with `interrupted` set;
  // in a block's pretest here, at once, without writing that block
  // (pretest->interrupted).
  [[nodiscard]] PairMatchingSummary Match(
      const ImageIdPairs& pairs,
      std::optional<BlockPretester::Untested> pretest = std::nullopt,
      ImageIdPairs* failed = nullptr);

 private:
  // Throws when a block's pairs are not in the database after its commit.
  void CheckCommitted(const ImageIdPairs& block, size_t num_committed) const;
  // Match() of the blocks on this process / on the ranks; false when stopped.
  bool MatchHere(const std::vector<ImageIdPairs>& blocks,
                 std::optional<BlockPretester::Untested> pretest,
                 PairMatchingSummary* summary, ImageIdPairs* failed);
  bool MatchOnRanks(const std::vector<ImageIdPairs>& blocks,
                    std::optional<BlockPretester::Untested> pretest,
                    PairMatchingSummary* summary, ImageIdPairs* failed);

  const colmap::SiftMatchingOptions options_;
  const size_t block_size_;
  colmap::Database* database_;
  const StopCallback stop_;
  MpiJobScheduler* scheduler_;
  MatchingJobMaker* job_maker_;
  // Per rank, the images its scratch database holds (scratch_matcher.h).
  std::map<int, std::set<colmap::image_t>> held_;
  // The matcher on `database` and its pretester (made when first asked
  // for); none when the ranks match.
  std::unique_ptr<BlockMatcher> matcher_;
  const BlockMatcherOptions matcher_options_;
  std::unique_ptr<BlockPretester> pretester_;
};

}  // namespace colmap_ext
