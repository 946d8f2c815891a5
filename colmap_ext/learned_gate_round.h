// The first round of a learned prior gate (retrieval/footprint.h): with
// position priors and the adaptive selection, `colmap vlad_hnsw_matcher`
// first matches the pairs within a narrow gate, fits the survey's image
// footprint to those that verify, and retrieves again through the gate that
// footprint gives.
#pragma once

#include <optional>
#include <vector>

#include "base/database.h"
#include "colmap_ext/database_feature_source.h"
#include "colmap_ext/pair_matching.h"
#include "colmap_ext/run_summary.h"
#include "colmap_ext/vlad_hnsw_options.h"
#include "retrieval/pair_retriever.h"

namespace colmap_ext {

// Whether this run learns its prior gate: asked for, with the adaptive
// selection and the priors not off. Fixed top-N keeps the fixed gate, for
// comparisons (the OpenSfM-style rule).
bool LearnsGate(const VladHnswMatchingOptions& options);

// The retrieval's options for its first round: the narrow gate when
// learning, round (across_scale 1).
retrieval::PairRetrieverOptions FirstRoundOptions(
    const VladHnswMatchingOptions& options);

// The first round of a learned gate: matches the narrow gate's `pairs`
// (unless `matcher` is null: retrieval only), then replaces them by the
// learned gate's, described in `learned`; the first round's pairs stay
// among them, as they are matched already. False when interrupted (the
// pairs are then the first round's).
[[nodiscard]] bool FirstRound(const VladHnswMatchingOptions& options,
                              const DatabaseFeatureSource& source,
                              const colmap::Database& database,
                              int min_num_inliers, PairMatcher* matcher,
                              retrieval::PairRetriever* retriever,
                              retrieval::ImageIndexPairs* pairs,
                              std::optional<LearnedGateFigures>* learned,
                              std::vector<MatchingStageFigures>* stages);

}  // namespace colmap_ext
