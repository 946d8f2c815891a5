// Matching a block of pairs away from the survey database, for the ranks of
// a distributed run (mpirun). Only rank 0 touches the survey database: it
// reads the rows of a block's cameras, images, keypoints and descriptors
// (those the rank does not hold yet) and sends them with the block; the
// rank copies them byte for byte into a node-local scratch database in
// COLMAP's schema, where the block matcher (block_matcher.h) matches and
// verifies the block with every SiftMatching.* option; the results travel
// back to rank 0, which alone writes them into the survey database. A block
// the stage pretests (block_pretester.h) is pretested on the rank too, from
// the same rows, and only its passing pairs are matched. (SQLite,
// in COLMAP's WAL mode, must not be shared across nodes: "WAL does not work
// over a network filesystem"; COLMAP issue #527 is a database corrupted by
// concurrent writers.)
#pragma once

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "base/database.h"
#include "colmap_ext/matching/block_matcher.h"
#include "colmap_ext/mpi/mpi_jobs.h"
#include "colmap_ext/matching/block_pretester.h"
#include "colmap_ext/database/sqlite_connection.h"
#include "feature/sift.h"
#include "retrieval/types.h"

namespace colmap_ext {

struct MatchedBlock {
  double seconds = 0;  // pretest, matching and verification on the rank
  std::vector<MatchedPair> pairs;  // the block's pairs that were matched
  // With a pretest: the pairs that failed it (not matched), how many pairs
  // it tested and its time.
  retrieval::ImageIdPairs failed;
  uint32_t num_tested = 0;
  double pretest_seconds = 0;
};

std::string EncodeMatchedBlock(const MatchedBlock& block);
// Throws std::runtime_error on a truncated or malformed message.
MatchedBlock DecodeMatchedBlock(const std::string& bytes);

// Rank 0: a block's job, made from the survey database (read-only).
class MatchingJobMaker {
 public:
  MatchingJobMaker(const std::string& database_path, double lock_timeout);
  // The block, its pretest (none: matched whole) and the rows of its images
  // that `held` lacks; afterwards `held` is the block's images, as the
  // rank's scratch database will be.
  std::string Make(const retrieval::ImageIdPairs& pairs,
                   std::set<colmap::image_t>* held,
                   std::optional<BlockPretester::Untested> pretest = std::nullopt);

 private:
  const std::string database_path_;
  SqliteConnection survey_;
};

// Any rank: matches the blocks of MatchingJobMaker::Make.
class ScratchMatcher {
 public:
  // Nothing is created before the first Match. A block's pretest runs to
  // its end (the rank finishes its block on Ctrl-C).
  ScratchMatcher(const colmap::SiftMatchingOptions& options,
                 const BlockMatcherOptions& matcher);
  // Removes the scratch database.
  ~ScratchMatcher();
  ScratchMatcher(const ScratchMatcher&) = delete;
  ScratchMatcher& operator=(const ScratchMatcher&) = delete;

  MatchedBlock Match(const std::string& job);

 private:
  void Open();

  const colmap::SiftMatchingOptions options_;
  const BlockMatcherOptions matcher_;
  std::string scratch_path_;
  std::unique_ptr<colmap::Database> scratch_;  // COLMAP's view of the scratch
  std::unique_ptr<SqliteConnection> sql_;      // ours, for the row copies
  std::unique_ptr<BlockPretester> pretester_;  // on the scratch, when asked
};

// The job every rank runs: a block of pairs in, its MatchedBlock out.
MpiJobFunction ScratchMatchingJob(std::shared_ptr<ScratchMatcher> matcher);

}  // namespace colmap_ext
