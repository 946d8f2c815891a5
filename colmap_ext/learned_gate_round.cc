#include "colmap_ext/learned_gate_round.h"

#include <iostream>
#include <set>
#include <unordered_map>
#include <utility>

#include "colmap_ext/matching_stages.h"
#include "retrieval/footprint.h"
#include "util/misc.h"

namespace colmap_ext {
namespace {

// The inliers of the first round's pairs that verified (>= min_num_inliers)
// in the database, in the pairs' order; `figures` counts them.
std::vector<retrieval::IndexedInliers> FirstRoundInliers(
    const colmap::Database& database, const DatabaseFeatureSource& source,
    const retrieval::ImageIndexPairs& first, const int min_num_inliers,
    LearnedGateFigures* figures) {
  std::unordered_map<colmap::image_pair_t, int> inliers;
  for (const auto& p : ReadVerifiedPairs(database, min_num_inliers)) {
    inliers[colmap::Database::ImagePairToPairId(p.image_id1, p.image_id2)] =
        p.num_inliers;
  }
  const ImageIdPairs ids = ToImageIds(first, source);
  std::vector<retrieval::IndexedInliers> verified;
  for (size_t k = 0; k < first.size(); ++k) {
    const auto it = inliers.find(
        colmap::Database::ImagePairToPairId(ids[k].first, ids[k].second));
    if (it != inliers.end()) {
      verified.push_back({first[k].first, first[k].second, it->second});
    }
  }
  figures->first_round_pairs = first.size();
  figures->first_round_verified = verified.size();
  return verified;
}

// The learned gate: the first round's verified pairs fit the footprint, and
// the retriever chooses the pairs again through the gate it gives (without
// a fit, through the fixed gate). The first round's pairs stay chosen: they
// are matched already.
retrieval::ImageIndexPairs LearnGate(const VladHnswMatchingOptions& options,
                                     const DatabaseFeatureSource& source,
                                     const colmap::Database& database,
                                     const int min_num_inliers,
                                     const retrieval::ImageIndexPairs& first,
                                     retrieval::PairRetriever* retriever,
                                     LearnedGateFigures* figures) {
  const std::vector<retrieval::IndexedInliers> verified =
      FirstRoundInliers(database, source, first, min_num_inliers, figures);
  const std::vector<retrieval::FootprintSample> samples =
      retrieval::FootprintSamples(*retriever->Gate(), verified);
  const std::optional<retrieval::Footprint> footprint =
      retrieval::FitFootprint(samples, options.footprint);
  retrieval::PriorOptions gate = options.retrieval.priors;
  if (footprint) {
    gate = retrieval::LearnedGate(gate, *footprint, options.footprint);
    figures->fitted = true;
    figures->num_samples = footprint->num_samples;
    figures->num_images = footprint->num_images;
    figures->footprint_along = footprint->along;
    figures->footprint_across = footprint->across;
    std::cout << colmap::StringPrintf(
                     "Learned gate: %zu of %zu first-round pairs verified; "
                     "footprint %.2f x %.2f local spacings (along x across the "
                     "track, %d pair ends from %d images): gate %.2f spacings, "
                     "across the track %.2f times wider",
                     verified.size(), first.size(), footprint->along,
                     footprint->across, footprint->num_samples,
                     footprint->num_images, gate.gate_spacings,
                     gate.across_scale)
              << std::endl;
  } else {
    std::cerr << colmap::StringPrintf(
                     "WARNING: the gate could not be learned: %zu of %zu "
                     "first-round pairs verified (at least %d pair ends from "
                     "%d images needed%s); using the fixed gate of %.2f "
                     "spacings, across scale %.2f (--VladHnswMatching."
                     "prior_gate_spacings, prior_across_scale)",
                     verified.size(), first.size(), options.footprint.min_samples,
                     options.footprint.min_images,
                     options.retrieval_only
                         ? "; retrieval_only reads the verifications the "
                           "database already has"
                         : "",
                     gate.gate_spacings, gate.across_scale)
              << std::endl;
  }
  std::set<std::pair<int, int>> pairs(first.begin(), first.end());
  for (const auto& p : retriever->Reselect(gate.gate_spacings, gate.across_scale)) {
    pairs.insert(p);
  }
  return retrieval::ImageIndexPairs(pairs.begin(), pairs.end());
}

}  // namespace

bool LearnsGate(const VladHnswMatchingOptions& options) {
  return options.footprint.learn &&
         options.retrieval.selection.mode == retrieval::SelectionMode::kAdaptive &&
         options.retrieval.priors.use != retrieval::PriorUse::kOff;
}

retrieval::PairRetrieverOptions FirstRoundOptions(
    const VladHnswMatchingOptions& options) {
  retrieval::PairRetrieverOptions first = options.retrieval;
  if (LearnsGate(options)) {
    first.priors.gate_spacings = options.footprint.core_spacings;
    first.priors.across_scale = 1;
  }
  return first;
}

bool FirstRound(const VladHnswMatchingOptions& options,
                const DatabaseFeatureSource& source,
                const colmap::Database& database, const int min_num_inliers,
                PairMatcher* matcher, retrieval::PairRetriever* retriever,
                retrieval::ImageIndexPairs* pairs,
                std::optional<LearnedGateFigures>* learned,
                std::vector<MatchingStageFigures>* stages) {
  if (matcher) {
    colmap::PrintHeading1(colmap::StringPrintf(
        "First round: the pairs within %.2f local spacings, to learn the gate",
        options.footprint.core_spacings));
    if (!MatchStage("First round", ToImageIds(*pairs, source), min_num_inliers,
                    matcher, stages)) {
      return false;
    }
  }
  learned->emplace();
  *pairs = LearnGate(options, source, database, min_num_inliers, *pairs,
                     retriever, &**learned);
  return true;
}


}  // namespace colmap_ext
