// Feature matching and geometric verification of given lists of image pairs
// through COLMAP's own SiftFeatureMatcher, as VocabTreeFeatureMatcher and
// ImagePairsFeatureMatcher do it (feature/matching.cc): block by block, each
// block's matches and two-view geometries committed in one transaction, so an
// interrupted or killed run keeps every finished block and a rerun matches
// only the pairs that are still missing.
#pragma once

#include <functional>
#include <map>
#include <set>
#include <memory>
#include <type_traits>
#include <utility>
#include <string>
#include <vector>

#include "base/database.h"
#include "colmap_ext/block_matcher.h"
#include "colmap_ext/mpi_jobs.h"
#include "colmap_ext/scratch_matcher.h"
#include "common/stop.h"
#include "feature/matching.h"
#include "feature/sift.h"
#include "retrieval/transitive_pairs.h"

namespace colmap_ext {

// Image-id pairs as retrieval names them (colmap::image_t is uint32_t).
using retrieval::ImageIdPairs;
static_assert(std::is_same_v<colmap::image_t, uint32_t>);

struct PairMatchingSummary {
  size_t num_pairs = 0;            // distinct pairs asked for
  size_t num_already_matched = 0;  // skipped: matches and geometry existed
  size_t num_matched = 0;          // matched and committed by this call
  size_t num_verified = 0;         // of all asked, >= min_num_inliers inliers
  bool interrupted = false;        // stopped between blocks; rest not matched
  std::vector<size_t> blocks_per_rank;  // blocks matched by each MPI rank
};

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
  // geometries one block at a time. When `stop` fires it returns after the
  // current block with `interrupted` set.
  [[nodiscard]] PairMatchingSummary Match(const ImageIdPairs& pairs);

 private:
  // Throws when a block's pairs are not in the database after its commit.
  void CheckCommitted(const ImageIdPairs& block, size_t num_committed) const;
  // Match() of the blocks on this process / on the ranks; false when stopped.
  bool MatchHere(const std::vector<ImageIdPairs>& blocks,
                 PairMatchingSummary* summary);
  bool MatchOnRanks(const std::vector<ImageIdPairs>& blocks,
                    PairMatchingSummary* summary);

  const colmap::SiftMatchingOptions options_;
  const size_t block_size_;
  colmap::Database* database_;
  const StopCallback stop_;
  MpiJobScheduler* scheduler_;
  MatchingJobMaker* job_maker_;
  // Per rank, the images its scratch database holds (scratch_matcher.h).
  std::map<int, std::set<colmap::image_t>> held_;
  // The matcher on `database`; none when the ranks match.
  std::unique_ptr<BlockMatcher> matcher_;
};

}  // namespace colmap_ext
