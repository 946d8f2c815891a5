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
#include <vector>

#include "base/database.h"
#include "colmap_ext/database/database_feature_source.h"
#include "colmap_ext/matching/pair_matching.h"
#include "colmap_ext/matching/pair_pretester.h"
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

// One stage of matching (the retrieved pairs, an expansion round, the
// top-up, a learned gate's first round), logged as "`stage`: ..." and added
// to `stages`; false when interrupted. With `pretest`, each block's pairs
// are pretested before their matching (PairMatcher::Match); those that fail
// go to `failed`.
[[nodiscard]] bool MatchStage(
    const std::string& stage, const ImageIdPairs& pairs, int min_num_inliers,
    PairMatcher* matcher, std::vector<MatchingStageFigures>* stages,
    std::optional<PairPretester::Untested> pretest = std::nullopt,
    ImageIdPairs* failed = nullptr);

// Matches the retrieved `pairs` (pretested unless options.pretest_retrieved
// is off), then options.expansion_rounds expansion rounds, then the
// top-up (pretested) of the images with too few verified partners; each
// stage's figures go to `stages`. False when interrupted.
[[nodiscard]] bool MatchPairs(const VladHnswMatchingOptions& options,
                              const ImageIdPairs& pairs, int min_num_inliers,
                              const TopUpRanking& ranking,
                              colmap::Database* database, PairMatcher* matcher,
                              std::vector<MatchingStageFigures>* stages);

// The pairs that `stages` matched in this run.
size_t NumMatchedNow(const std::vector<MatchingStageFigures>& stages);

}  // namespace colmap_ext
