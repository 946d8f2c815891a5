#include "colmap_ext/matching/matching_stages.h"

#include <algorithm>
#include <cctype>
#include <iostream>
#include <memory>
#include <unordered_map>
#include <unordered_set>

#include "retrieval/topup_pairs.h"
#include "retrieval/expansion_pairs.h"
#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

void PrintMatchingSummary(const std::string& stage,
                          const PairMatchingSummary& summary,
                          const int min_num_inliers, const double seconds) {
  std::cout << colmap::StringPrintf(
                   "%s: %zu pairs, %zu already matched and skipped, %zu "
                   "matched now, %zu verified (>= %d inliers) in %.3fs",
                   stage.c_str(), summary.num_pairs,
                   summary.num_already_matched, summary.num_matched,
                   summary.num_verified, min_num_inliers, seconds)
            << std::endl;
}

// A stage's name in the summary: its log name with a lower-case first letter.
std::string SummaryName(std::string stage) {
  stage[0] = static_cast<char>(std::tolower(stage[0]));
  return stage;
}

// The keypoints of image b in the verified inlier matches of (b, a),
// ascending (retrieval::InlierKeypoints).
std::vector<uint32_t> InlierKeypoints(const colmap::Database& database,
                                      const uint32_t b, const uint32_t a) {
  std::vector<uint32_t> keypoints;
  for (const colmap::FeatureMatch& match :
       database.ReadTwoViewGeometry(b, a).inlier_matches) {
    keypoints.push_back(match.point2D_idx1);
  }
  std::sort(keypoints.begin(), keypoints.end());
  return keypoints;
}

// Round `round`'s candidates from the verified pairs so far (`verified`);
// in a follow-up round only the images of `gaining` keep candidates.
ImageIdPairs ExpansionPairs(const VladHnswMatchingOptions& options,
                            const int round,
                            const std::vector<retrieval::VerifiedPair>& verified,
                            const colmap::Database& database,
                            const ChosenPairs& chosen,
                            const std::vector<uint32_t>& gaining) {
  const bool follow_up = round > options.expansion_rounds;
  const std::unordered_set<uint32_t> keeping(gaining.begin(), gaining.end());
  const ImageIdPairs pairs = retrieval::ExpansionCandidates(
      verified, options.expansion,
      [&chosen](uint32_t a, uint32_t b) { return chosen.Contains(a, b); },
      [&database](uint32_t b, uint32_t a) { return InlierKeypoints(database, b, a); },
      follow_up ? std::function<bool(uint32_t)>([&keeping](uint32_t image) {
        return keeping.count(image) > 0;
      })
                : nullptr);
  const std::string which =
      follow_up ? colmap::StringPrintf(
                      "%d, for the %zu image(s) the last round gave a partner "
                      "among their %d strongest",
                      round, gaining.size(),
                      options.expansion.num_strong_partners)
                : colmap::StringPrintf("%d/%d", round, options.expansion_rounds);
  colmap::PrintHeading1(colmap::StringPrintf(
      "Match-graph expansion [%s]: %zu pairs closing verified triangles%s",
      which.c_str(), pairs.size(),
      options.expansion.min_chained_matches > 0
          ? colmap::StringPrintf(" with >= %d chained matches",
                                 options.expansion.min_chained_matches)
                .c_str()
          : ""));
  return pairs;
}

// One stage of matching (the retrieved pairs, an expansion round, the
// top-up), logged as "`stage`: ..." and added to `stages`; false when
// interrupted. With `pretest`, each block's pairs are pretested before their
// matching (PairMatcher::Match); those that fail go to `failed`.
bool MatchStage(const std::string& stage, const ImageIdPairs& pairs,
                const int min_num_inliers, PairMatcher* matcher,
                std::vector<MatchingStageFigures>* stages,
                const std::optional<BlockPretester::Untested> pretest = std::nullopt,
                ImageIdPairs* failed = nullptr) {
  colmap::Timer timer;
  timer.Start();
  const PairMatchingSummary summary = matcher->Match(pairs, pretest, failed);
  const double seconds = timer.ElapsedSeconds();
  PrintMatchingSummary(stage, summary, min_num_inliers, seconds);
  stages->push_back({SummaryName(stage), summary, seconds});
  return !summary.interrupted;
}

// A stage (MatchStage) whose blocks are pretested or not; the pairs it
// matches (or would) are added to state->chosen, those that fail their
// pretest to state->failed. False when interrupted.
bool PretestAndMatchStage(const std::string& stage, const std::string& what,
                          const ImageIdPairs& pairs, const bool pretested,
                          const BlockPretester::Untested untested,
                          const int min_num_inliers, const int num_features,
                          PairMatcher* matcher, MatchingState* state) {
  ImageIdPairs rejected;
  const bool complete =
      MatchStage(stage, pairs, min_num_inliers, matcher, &state->stages,
                 pretested ? std::optional<BlockPretester::Untested>(untested)
                           : std::nullopt,
                 &rejected);
  state->chosen.Add(Without(pairs, rejected));
  state->failed.Add(rejected);
  const std::optional<PretestFigures>& figures = state->stages.back().pairs.pretest;
  if (!figures) return complete;
  if (figures->interrupted) {
    std::cout << colmap::StringPrintf(
                     "Pretest of %s: interrupted after %.1f s in a block, "
                     "which is not written",
                     what.c_str(), figures->seconds)
              << std::endl;
  } else if (!complete) {
    std::cout << colmap::StringPrintf(
                     "Pretest of %s: interrupted between blocks; %zu of %zu "
                     "pairs passed so far (%zu tested) in %.1f s",
                     what.c_str(), figures->num_passed, figures->num_pairs,
                     figures->num_tested, figures->seconds)
              << std::endl;
  } else {
    std::cout << colmap::StringPrintf(
                     "Pretest of %s: %zu of %zu pairs pass (%zu tested; the "
                     "rest matched already%s) in %.1f s, block by block",
                     what.c_str(), figures->num_passed, figures->num_pairs,
                     figures->num_tested,
                     untested == BlockPretester::Untested::kWholeImages
                         ? colmap::StringPrintf(
                               " or of images with at most %d features, which "
                               "the matching matches as cheaply",
                               num_features)
                               .c_str()
                         : "",
                     figures->seconds)
              << std::endl;
  }
  return complete;
}

// The verified pairs among the chosen: those the last expansion round read
// (taken from the state), else read from the database now.
std::vector<retrieval::VerifiedPair> TakeVerified(const colmap::Database& database,
                                                  const int min_num_inliers,
                                                  MatchingState* state) {
  std::vector<retrieval::VerifiedPair> verified =
      state->verified ? std::move(*state->verified)
                      : state->chosen.Verified(database, min_num_inliers);
  state->verified.reset();
  return verified;
}

}  // namespace

size_t NumMatchedNow(const std::vector<MatchingStageFigures>& stages) {
  size_t num_matched = 0;
  for (const auto& stage : stages) num_matched += stage.pairs.num_matched;
  return num_matched;
}

TopUpRanking RankingOf(const retrieval::PairRetriever& retriever,
                       const DatabaseFeatureSource& source) {
  auto index_of = std::make_shared<std::unordered_map<uint32_t, int>>();
  TopUpRanking ranking;
  for (int i = 0; i < source.NumImages(); ++i) {
    ranking.images.push_back(source.Image(i).ImageId());
    (*index_of)[ranking.images.back()] = i;
  }
  ranking.ranked = [&retriever, &source, index_of](uint32_t image, int count) {
    std::vector<uint32_t> ids;
    for (const int j : retriever.RankedNeighbors(index_of->at(image), count)) {
      ids.push_back(source.Image(j).ImageId());
    }
    return ids;
  };
  return ranking;
}

void ChosenPairs::Add(const ImageIdPairs& pairs) {
  for (const auto& p : pairs) {
    ids_.insert(colmap::Database::ImagePairToPairId(p.first, p.second));
  }
}

bool ChosenPairs::Contains(const uint32_t a, const uint32_t b) const {
  return ids_.count(colmap::Database::ImagePairToPairId(a, b)) > 0;
}

std::vector<retrieval::VerifiedPair> ChosenPairs::Verified(
    const colmap::Database& database, const int min_num_inliers) const {
  std::vector<retrieval::VerifiedPair> verified;
  for (const auto& p : ReadVerifiedPairs(database, min_num_inliers)) {
    if (Contains(p.image_id1, p.image_id2)) verified.push_back(p);
  }
  return verified;
}

bool MatchRetrievedPairs(const VladHnswMatchingOptions& options,
                         const ImageIdPairs& pairs, const int min_num_inliers,
                         PairMatcher* matcher, MatchingState* state) {
  // The expansion rounds' pairs are known only once the stage before them is
  // matched, so the blocks' times left are their stage's.
  colmap::PrintHeading1(
      options.expansion_rounds > 0
          ? colmap::StringPrintf("Matching and verifying the retrieved pairs (%d "
                                 "expansion round(s) follow; the times left are "
                                 "this stage's)",
                                 options.expansion_rounds)
          : std::string("Matching and verifying the retrieved pairs"));
  // A retrieved pair of images with few features is matched as cheaply as
  // pretested; a top-up pair is always pretested, as most of them fail.
  return PretestAndMatchStage("Matching", "the retrieved pairs", pairs,
                              options.pretest_retrieved,
                              BlockPretester::Untested::kWholeImages,
                              min_num_inliers,
                              options.matching.pretest.num_features, matcher,
                              state);
}

bool ExpandMatchGraph(const VladHnswMatchingOptions& options, const int round,
                      const int min_num_inliers, const colmap::Database& database,
                      PairMatcher* matcher, MatchingState* state) {
  const std::vector<retrieval::VerifiedPair> before =
      TakeVerified(database, min_num_inliers, state);
  const ImageIdPairs expansion = ExpansionPairs(options, round, before, database,
                                                state->chosen, state->gaining);
  state->chosen.Add(expansion);
  state->gaining.clear();
  if (!MatchStage(colmap::StringPrintf("Expansion %d", round), expansion,
                  min_num_inliers, matcher, &state->stages)) {
    return false;
  }
  state->verified = state->chosen.Verified(database, min_num_inliers);
  state->gaining = retrieval::ImagesGainingStrongPartners(
      before, *state->verified, options.expansion.num_strong_partners);
  return true;
}

bool TopUpWeakImages(const VladHnswMatchingOptions& options,
                     const int min_num_inliers, const TopUpRanking& ranking,
                     const colmap::Database& database, PairMatcher* matcher,
                     MatchingState* state) {
  if (options.topup.min_partners == 0) return true;
  int num_weak = 0;
  const ChosenPairs& chosen = state->chosen;
  const ChosenPairs& failed = state->failed;
  const ImageIdPairs candidates = retrieval::TopUpCandidates(
      ranking.images, TakeVerified(database, min_num_inliers, state),
      options.topup,
      ranking.ranked,
      [&chosen, &failed](uint32_t a, uint32_t b) {
        return chosen.Contains(a, b) || failed.Contains(a, b);
      },
      &num_weak);
  colmap::PrintHeading1(colmap::StringPrintf(
      "Top-up: %d image(s) with fewer than %d verified partners%s, or cut "
      "off from the largest part; %zu new pairs among their %d most similar "
      "images",
      num_weak, options.topup.min_partners,
      options.topup.partner_ratio > 0
          ? colmap::StringPrintf(" and than %.2f x their partners' median",
                                 options.topup.partner_ratio)
                .c_str()
          : "",
      candidates.size(), options.topup.num_neighbors));
  return PretestAndMatchStage("Top-up", "the top-up pairs", candidates,
                              /*pretested=*/true, BlockPretester::Untested::kNone,
                              min_num_inliers,
                              options.matching.pretest.num_features, matcher,
                              state);
}

}  // namespace colmap_ext
