// The matching stages of `colmap vlad_hnsw_matcher` after retrieval: the
// retrieved pairs (pretested block by block), the match-graph expansion
// rounds (paper Sec. III.D's pairs, widened by verified triangles), then the
// top-up of weak images. Each stage is matched through PairMatcher, so it is
// committed block by block and resumes where it stopped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "base/database.h"
#include "colmap_ext/database/database_feature_source.h"
#include "colmap_ext/matching/pair_matching.h"
#include "colmap_ext/matching/block_pretester.h"
#include "colmap_ext/reporting/run_summary.h"
#include "colmap_ext/options/vlad_hnsw_options.h"
#include "retrieval/pair_retriever.h"

namespace colmap_ext {

// What the top-up draws from: the survey's images and their VLAD rankings,
// in image ids.
struct TopUpRanking {
  std::vector<uint32_t> images;
  std::function<std::vector<uint32_t>(uint32_t image, int count)> ranked;
};

// The ranking of `retriever`'s global descriptors over `source`'s images;
// both must outlive it.
TopUpRanking RankingOf(const retrieval::PairRetriever& retriever,
                       const DatabaseFeatureSource& source);

// The pairs this run chose (the retrieved ones, then each expansion
// round's and the top-up's) and those that failed their pretest. The
// expansion and the top-up see only these pairs and their verifications, so
// that a rerun after an interruption proposes the same rounds again (and
// finds them partly matched) instead of expanding from pairs matched in a
// later round.
class ChosenPairs {
 public:
  void Add(const ImageIdPairs& pairs);
  bool Contains(uint32_t a, uint32_t b) const;
  // The verified pairs (>= min_num_inliers) of the database among these.
  std::vector<retrieval::VerifiedPair> Verified(const colmap::Database& database,
                                                int min_num_inliers) const;

 private:
  std::unordered_set<uint64_t> ids_;
};

struct MatchingState {
  ChosenPairs chosen;  // matched, or to be
  ChosenPairs failed;  // failed their pretest
  // After an expansion round: the images it gave a partner among their
  // options.expansion.num_strong_partners strongest, ascending.
  std::vector<uint32_t> gaining;
  // After an expansion round: the verified pairs among `chosen`, read from
  // the database once for the round's gain and for the stage after it.
  std::optional<std::vector<retrieval::VerifiedPair>> verified;
  std::vector<MatchingStageFigures> stages;
};

// The stages after retrieval, in this order; each false when interrupted.
// The retrieved `pairs`, pretested block by block unless
// options.pretest_retrieved is off, then matched.
[[nodiscard]] bool MatchRetrievedPairs(const VladHnswMatchingOptions& options,
                                       const ImageIdPairs& pairs,
                                       int min_num_inliers, PairMatcher* matcher,
                                       MatchingState* state);
// Expansion round `round`: the pairs closing verified triangles, chained by
// their inlier matches, matched; state->gaining then holds the images the
// round gave a strong partner. Rounds past options.expansion_rounds are
// follow-ups: only the images of state->gaining keep candidates.
[[nodiscard]] bool ExpandMatchGraph(const VladHnswMatchingOptions& options,
                                    int round, int min_num_inliers,
                                    const colmap::Database& database,
                                    PairMatcher* matcher, MatchingState* state);
// The top-up (unless options.topup.min_partners is 0): the images with too
// few verified partners pretest their most similar images by VLAD; the
// pairs that pass are matched.
[[nodiscard]] bool TopUpWeakImages(const VladHnswMatchingOptions& options,
                                   int min_num_inliers,
                                   const TopUpRanking& ranking,
                                   const colmap::Database& database,
                                   PairMatcher* matcher, MatchingState* state);

// The pairs that `stages` matched in this run.
size_t NumMatchedNow(const std::vector<MatchingStageFigures>& stages);

}  // namespace colmap_ext
