// The whole of `colmap vlad_hnsw_matcher` on one open database, as its
// stages: the retrieval (codebook, VLAD, index, the adaptive cut, the
// priors' veto and top-up), the pretest and matching of the retrieved pairs,
// the expansion rounds and the top-up; each stage is committed block by
// block and resumes where it stopped (matching_stages.h). It knows nothing
// of the command line: the command parses the options, checks the paths and
// the database, sets up MPI and calls Run().
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "base/database.h"
#include "colmap_ext/database/database_feature_source.h"
#include "colmap_ext/matching/matching_stages.h"
#include "colmap_ext/matching/pair_matching.h"
#include "colmap_ext/options/vlad_hnsw_options.h"
#include "colmap_ext/reporting/run_summary.h"
#include "feature/sift.h"
#include "retrieval/pair_retriever.h"

namespace colmap_ext {

// Makes the matcher of the pairs once the retrieval is done (in this
// process, or handing blocks to MPI ranks).
using PairMatcherFactory = std::function<std::unique_ptr<PairMatcher>()>;

class MatchingController {
 public:
  // `make_matcher` is called after the retrieval, unless
  // options.retrieval_only; `database` must outlive the controller.
  MatchingController(const VladHnswMatchingOptions& options,
                     const colmap::SiftMatchingOptions& sift_options,
                     colmap::Database* database, PairMatcherFactory make_matcher);

  // The stages in order. Throws std::runtime_error for unusable input
  // (too few images, a codebook of another kind, use_priors on without
  // priors) before anything is written, and Stopped when interrupted
  // during the retrieval. The summary says whether the matching completed
  // (false: interrupted, the committed blocks kept).
  MatcherSummary Run();

 private:
  // Refuses fewer than 2 images and names a match list cannot hold.
  void CheckImages() const;
  // Codebook (read, or trained and written), priors, retrieval.
  retrieval::ImageIndexPairs Retrieve();
  // What the retrieval did, logged and in the summary.
  MatcherSummary ReportRetrieval(const retrieval::ImageIndexPairs& pairs) const;
  void WriteMatchList(const retrieval::ImageIndexPairs& pairs) const;
  // The retrieved pairs, the expansion rounds, the top-up; false when
  // interrupted.
  bool Match(const retrieval::ImageIndexPairs& pairs, MatchingState* state);

  const VladHnswMatchingOptions options_;
  const int min_num_inliers_;
  colmap::Database* database_;
  PairMatcherFactory make_matcher_;
  std::unique_ptr<PairMatcher> matcher_;
  DatabaseFeatureSource source_;
  retrieval::PairRetriever retriever_;
  bool codebook_read_ = false;
};

}  // namespace colmap_ext
