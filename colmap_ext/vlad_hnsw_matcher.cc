#include "colmap_ext/vlad_hnsw_matcher.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "base/database.h"
#include "colmap_ext/atomic_file.h"
#include "colmap_ext/command_util.h"
#include "colmap_ext/database_check.h"
#include "colmap_ext/database_feature_source.h"
#include "colmap_ext/interrupt.h"
#include "colmap_ext/mpi_jobs.h"
#include "colmap_ext/mpi_session.h"
#include "colmap_ext/pair_matching.h"
#include "colmap_ext/pair_pretester.h"
#include "colmap_ext/quality_report.h"
#include "colmap_ext/run_summary.h"
#include "colmap_ext/scratch_matcher.h"
#include "colmap_ext/vlad_hnsw_options.h"
#include "common/progress.h"
#include "retrieval/footprint.h"
#include "retrieval/topup_pairs.h"
#include "retrieval/transitive_pairs.h"
#include "util/misc.h"
#include "util/option_manager.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

void WarnAboutSkippedImages(const DatabaseFeatureSource& source) {
  if (source.SkippedImages().empty()) return;
  std::cerr << "WARNING: " << source.SkippedImages().size()
            << " image(s) have no descriptors and are left out (first: "
            << source.SkippedImages().front()
            << "); run colmap feature_extractor on them to include them."
            << std::endl;
}

// Refuses fewer than 2 images; warns where the retriever will cap the
// options to the survey (it retrieves at most n - 1 neighbours).
void CheckEnoughImages(const DatabaseFeatureSource& source,
                       const retrieval::PairRetrieverOptions& options) {
  const int n = source.NumImages();
  if (n < 2) {
    throw std::runtime_error(
        "the database has " + std::to_string(n) +
        " image(s) with descriptors; retrieval needs at least 2. Run colmap "
        "feature_extractor on the images first.");
  }
  const auto& selection = options.selection;
  if (selection.num_neighbors > n - 1) {
    std::cerr << "WARNING: " << selection.num_neighbors
              << " neighbours per image asked for, but the database has only "
              << n << " images: retrieving " << n - 1 << "." << std::endl;
  }
  if (selection.mode == retrieval::SelectionMode::kFixed &&
      selection.fixed_num_neighbors > n - 1) {
    std::cerr << "WARNING: fixed_num_neighbors " << selection.fixed_num_neighbors
              << " exceeds the " << n - 1
              << " other images: every image is paired with all others."
              << std::endl;
  }
}

// Reads the codebook file when it exists; the retriever trains otherwise.
bool LoadCodebook(const std::string& path, retrieval::PairRetriever* retriever) {
  if (path.empty() || !std::filesystem::exists(path)) return false;
  retrieval::Codebook codebook = retrieval::Codebook::Read(path);
  if (codebook.Dimension() != 128) {
    throw std::runtime_error("codebook " + path + " has words of dimension " +
                     std::to_string(codebook.Dimension()) +
                     ", SIFT descriptors have 128; pass another "
                     "--VladHnswMatching.codebook_path to train a new one");
  }
  std::cout << "Codebook: read " << codebook.NumWords() << " words from "
            << path << std::endl;
  retriever->SetCodebook(std::move(codebook));
  return true;
}

// Hands the database's position priors to the retriever, unless off;
// refuses use_priors on without usable priors before the retrieval starts.
void SetPriors(const VladHnswMatchingOptions& options,
               const DatabaseFeatureSource& source,
               retrieval::PairRetriever* retriever) {
  if (options.retrieval.priors.use == retrieval::PriorUse::kOff) return;
  retriever->SetPositionPriors(source.PositionPriors(options.prior_is_gps));
  const retrieval::PriorGateSummary* summary = retriever->PriorSummary();
  if (options.retrieval.priors.use == retrieval::PriorUse::kOn &&
      !summary->active) {
    throw std::runtime_error(
        "--VladHnswMatching.use_priors on, but " +
        std::to_string(summary->num_usable) + " of " +
        std::to_string(summary->num_images) +
        " images have a usable position prior (at least 2 needed); give "
        "the images GPS (EXIF, or the database's prior_tx/ty/tz) or use "
        "--VladHnswMatching.use_priors auto or off");
  }
}

// Says how the priors were used.
void ReportPriors(const VladHnswMatchingOptions& options,
                  const retrieval::PriorGateSummary* summary) {
  if (options.retrieval.priors.use == retrieval::PriorUse::kOff || !summary) {
    return;
  }
  const int without = summary->num_images - summary->num_usable;
  if (!summary->active) {
    std::cout << "Priors: " << summary->num_usable << " of "
              << summary->num_images
              << " images have a usable position prior, fewer than half: "
                 "pairs from VLAD alone (use_priors on would gate those that "
                 "have one)"
              << std::endl;
    return;
  }
  if (summary->num_usable == summary->num_rig) {
    std::cout << colmap::StringPrintf(
                     "Priors: none of the %d images is gated (median spacing "
                     "%.2f m)",
                     summary->num_images, summary->median_spacing)
              << std::endl;
  } else {
    std::cout << colmap::StringPrintf(
                     "Priors: %d of %d images gated by their position prior "
                     "(median spacing %.2f m, gate %.2f local spacings, across "
                     "the track %.2f times wider, at least %d pairs each or "
                     "%.0f %% of those within the gate)",
                     summary->num_usable - summary->num_rig,
                     summary->num_images, summary->median_spacing,
                     summary->gate_spacings, summary->across_scale,
                     options.retrieval.priors.min_pairs,
                     100 * options.retrieval.priors.min_pairs_share)
              << std::endl;
  }
  if (summary->num_on_line > 0) {
    std::cout << colmap::StringPrintf(
                     "Priors: %d images lie on one line with their nearest "
                     "(a corridor): at least %d pairs each or %.0f %% of "
                     "those within the gate",
                     summary->num_on_line, options.retrieval.priors.min_pairs,
                     100 * options.retrieval.priors.LineShare())
              << std::endl;
  }
  if (summary->num_rig > 0) {
    std::cout << "Priors: " << summary->num_rig
              << " images share their position with others (rig cameras): "
                 "paired by VLAD alone, their ground lies away from the "
                 "position"
              << std::endl;
  }
  if (without > 0) {
    std::cerr << "WARNING: " << without
              << " image(s) without a usable position prior are paired by "
                 "VLAD alone: "
              << summary->num_missing << " without one, " << summary->num_shared
              << " at a position shared by more than "
              << options.retrieval.priors.max_images_per_position
              << " images (a placeholder), " << summary->num_outliers
              << " far from all others" << std::endl;
  }
}

void SaveCodebook(const std::string& path, const retrieval::Codebook& codebook) {
  WriteFileAtomically(path, [&](std::ostream& file) { codebook.Write(&file); });
  std::cout << "Codebook: written to " << path << std::endl;
}

ImageIdPairs ToImageIds(const retrieval::ImageIndexPairs& pairs,
                        const DatabaseFeatureSource& source) {
  ImageIdPairs ids;
  ids.reserve(pairs.size());
  for (const auto& p : pairs) {
    ids.emplace_back(source.Image(p.first).ImageId(),
                     source.Image(p.second).ImageId());
  }
  return ids;
}

void WriteMatchList(const std::string& path,
                    const retrieval::ImageIndexPairs& pairs,
                    const DatabaseFeatureSource& source) {
  WriteFileAtomically(path, [&](std::ostream& file) {
    for (const auto& p : pairs) {
      file << source.Image(p.first).Name() << " "
           << source.Image(p.second).Name() << "\n";
    }
  });
  std::cout << "Match list: " << pairs.size() << " pairs written to " << path
            << std::endl;
}

// A line at most every 30 s during each of the two long stages of a large
// survey's retrieval (a small survey's prints none):
// "Global descriptors [12000/50000 images]: 30s elapsed, about 1.6 min left",
// "Nearest-neighbour search [40960/100000 queries]: 30s elapsed, ...".
retrieval::RetrievalProgress RetrievalProgressLines() {
  // One throttle per stage: each has its own clock.
  auto throttles = std::make_shared<std::array<LineThrottle, 2>>();
  return [throttles](const retrieval::RetrievalStage stage, const int done,
                     const int total, const double seconds) {
    const bool search = stage == retrieval::RetrievalStage::kSearch;
    if (done < total && (*throttles)[search ? 1 : 0].Due(seconds)) {
      std::cout << (search ? "Nearest-neighbour search [" : "Global descriptors [")
                << done << "/" << total << (search ? " queries]: " : " images]: ")
                << ProgressText(done, total, seconds) << std::endl;
    }
  };
}

const char* IndexName(const retrieval::IndexType type) {
  return type == retrieval::IndexType::kHnsw ? "hnsw" : "exact";
}

// The retrieval's figures, from the summary that also goes to summary.json;
// `word_dimension`: that of the codebook's words (SIFT's 128).
void PrintRetrievalSummary(const MatcherSummary& s, const int word_dimension) {
  if (s.pca) {
    std::cout << colmap::StringPrintf(
                     "Global descriptors: PCA of the %d-D VLADs to %d dimensions, "
                     "%s search",
                     static_cast<int>(s.num_codebook_words) * word_dimension,
                     s.descriptor_dimension, s.index.c_str())
              << std::endl;
  } else {
    std::cout << colmap::StringPrintf("Global descriptors: %d-D VLADs, %s search",
                                      s.descriptor_dimension, s.index.c_str())
              << std::endl;
  }
  const auto& t = s.retrieval_seconds;
  const auto& kept = s.pairs_per_image;
  const int n = static_cast<int>(kept.size());
  const auto [min_it, max_it] = std::minmax_element(kept.begin(), kept.end());
  std::cout << colmap::StringPrintf(
                   "Retrieval: %d images, %d pairs, %.1f pairs per image "
                   "(retrieved per image: min %d, max %d)\n"
                   "Elapsed: read %.3fs (within codebook and VLAD), codebook "
                   "%.3fs, VLAD %.3fs, index %.3fs, retrieval %.3fs",
                   n, static_cast<int>(s.num_retrieved_pairs),
                   n > 0 ? 2.0 * s.num_retrieved_pairs / n : 0.0, n ? *min_it : 0,
                   n ? *max_it : 0, t.read_seconds, t.codebook_seconds,
                   t.vlad_seconds, t.index_seconds, t.search_seconds)
            << std::endl;
}

// COLMAP's matching options as this build and rank can honour them: the
// CPU matcher without a GPU build; under MPI, SiftMatching.num_threads -1
// ("all cores") means this node's cores shared among its ranks.
colmap::SiftMatchingOptions MatchingOptionsForThisBuild(
    colmap::SiftMatchingOptions options, const MpiSession& session) {
  if (session.IsDistributed()) {
    options.num_threads = session.ThreadsPerRank(options.num_threads);
  }
#if !defined(CUDA_ENABLED) && !defined(OPENGL_ENABLED)
  if (options.use_gpu && session.IsCoordinator()) {
    std::cout << "Note: this colmap build has no GPU matcher; matching on the "
                 "CPU (SiftMatching.use_gpu ignored)."
              << std::endl;
  }
  options.use_gpu = false;
#endif
  return options;
}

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

// The pairs this run chose: the retrieved ones, then each expansion round's.
// Expansion sees only these pairs and their verifications, so that a rerun
// after an interruption proposes the same rounds again (and finds them
// partly matched) instead of expanding from pairs matched in a later round.
class ChosenPairs {
 public:
  void Add(const ImageIdPairs& pairs) {
    for (const auto& p : pairs) ids_.insert(Id(p.first, p.second));
  }
  bool Contains(const uint32_t a, const uint32_t b) const {
    return ids_.count(Id(a, b)) > 0;
  }
  std::vector<retrieval::VerifiedPair> Verified(
      const colmap::Database& database, const int min_num_inliers) const {
    std::vector<retrieval::VerifiedPair> verified;
    for (const auto& p : ReadVerifiedPairs(database, min_num_inliers)) {
      if (Contains(p.image_id1, p.image_id2)) verified.push_back(p);
    }
    return verified;
  }

 private:
  static colmap::image_pair_t Id(const uint32_t a, const uint32_t b) {
    return colmap::Database::ImagePairToPairId(a, b);
  }
  std::unordered_set<colmap::image_pair_t> ids_;
};

// A stage's name in the summary: its log name with a lower-case first letter.
std::string SummaryName(std::string stage) {
  stage[0] = static_cast<char>(std::tolower(stage[0]));
  return stage;
}

// One stage of matching (the retrieved pairs, an expansion round, the
// top-up), added to `stages`; false when interrupted. With `pretest`, each
// block's pairs are pretested before their matching (PairMatcher::Match);
// those that fail go to `failed`.
bool MatchStage(const std::string& stage, const ImageIdPairs& pairs,
                const int min_num_inliers, PairMatcher* matcher,
                std::vector<MatchingStageFigures>* stages,
                const std::optional<PairPretester::Untested> pretest = std::nullopt,
                ImageIdPairs* failed = nullptr) {
  colmap::Timer timer;
  timer.Start();
  const PairMatchingSummary summary = matcher->Match(pairs, pretest, failed);
  const double seconds = timer.ElapsedSeconds();
  PrintMatchingSummary(stage, summary, min_num_inliers, seconds);
  stages->push_back({SummaryName(stage), summary, seconds});
  return !summary.interrupted;
}

size_t NumMatchedNow(const std::vector<MatchingStageFigures>& stages) {
  size_t num_matched = 0;
  for (const auto& stage : stages) num_matched += stage.pairs.num_matched;
  return num_matched;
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

ImageIdPairs ExpansionPairs(const VladHnswMatchingOptions& options,
                            const int min_num_inliers, const int round,
                            const colmap::Database& database,
                            const ChosenPairs& chosen) {
  const ImageIdPairs pairs = retrieval::TransitivePairs(
      chosen.Verified(database, min_num_inliers), options.transitive,
      [&chosen](uint32_t a, uint32_t b) { return chosen.Contains(a, b); },
      [&database](uint32_t b, uint32_t a) { return InlierKeypoints(database, b, a); });
  colmap::PrintHeading1(colmap::StringPrintf(
      "Match-graph expansion [%d/%d]: %zu pairs closing verified triangles%s",
      round, options.transitive_iterations, pairs.size(),
      options.transitive.min_chained_matches > 0
          ? colmap::StringPrintf(" with >= %d chained matches",
                                 options.transitive.min_chained_matches)
                .c_str()
          : ""));
  return pairs;
}

// report_path/summary.json and report.html (colmap_ext/quality_report.h).
void WriteReport(const std::string& report_path, const std::string& database_path,
                 const MatcherSummary& summary) {
  namespace fs = std::filesystem;
  try {
    fs::create_directories(report_path);
    const std::string summary_path = (fs::path(report_path) / "summary.json").string();
    WriteSummaryFile(summary_path, MatcherSummaryJson(summary));
    WriteQualityReport({"matcher", database_path, summary_path,
                        (fs::path(report_path) / "report.html").string()});
  } catch (const std::exception& error) {
    std::cerr << "WARNING: no quality report in " << report_path << ": "
              << error.what() << "; the matches are complete." << std::endl;
  }
}

int ReportInterrupted(const size_t num_matched) {
  std::cerr << "ERROR: interrupted; the " << num_matched
            << " pairs matched in this run are committed to the database. Run "
               "the same command again to continue: it matches only the pairs "
               "that are still missing."
            << std::endl;
  return kExitInterrupted;
}

// What the top-up draws from: the survey's images and their VLAD rankings,
// in image ids.
struct TopUpRanking {
  std::vector<uint32_t> images;
  std::function<std::vector<uint32_t>(uint32_t image, int count)> ranked;
};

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

// A stage (MatchStage) whose blocks are pretested or not; the pairs it
// matches (or would) are added to `chosen`, those that fail their pretest to
// `failed`. False when interrupted.
bool PretestAndMatchStage(const std::string& stage, const std::string& what,
                          const ImageIdPairs& pairs, const bool pretested,
                          const PairPretester::Untested untested,
                          const int min_num_inliers, const int num_features,
                          PairMatcher* matcher, ChosenPairs* chosen,
                          ChosenPairs* failed,
                          std::vector<MatchingStageFigures>* stages) {
  ImageIdPairs rejected;
  const bool complete =
      MatchStage(stage, pairs, min_num_inliers, matcher, stages,
                 pretested ? std::optional<PairPretester::Untested>(untested)
                           : std::nullopt,
                 &rejected);
  chosen->Add(Without(pairs, rejected));
  failed->Add(rejected);
  const std::optional<PretestFigures>& figures = stages->back().pairs.pretest;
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
                     untested == PairPretester::Untested::kWholeImages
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

// Matches the retrieved pairs (pretested), then the expansion rounds, then
// the top-up (pretested); each stage's figures go to `stages`. False when
// interrupted.
bool MatchPairs(const VladHnswMatchingOptions& options, const ImageIdPairs& pairs,
                const int min_num_inliers, const TopUpRanking& ranking,
                colmap::Database* database, PairMatcher* matcher,
                std::vector<MatchingStageFigures>* stages) {
  const int num_features = options.matching.pretest.num_features;
  // The expansion rounds' pairs are known only once the stage before them is
  // matched, so the blocks' times left are their stage's.
  colmap::PrintHeading1(
      options.transitive_iterations > 0
          ? colmap::StringPrintf("Matching and verifying the retrieved pairs (%d "
                                 "expansion round(s) follow; the times left are "
                                 "this stage's)",
                                 options.transitive_iterations)
          : std::string("Matching and verifying the retrieved pairs"));
  ChosenPairs chosen;  // matched, or to be
  ChosenPairs failed;  // failed their pretest
  // A retrieved pair of images with few features is matched as cheaply as
  // pretested; a top-up pair is always pretested, as most of them fail.
  if (!PretestAndMatchStage("Matching", "the retrieved pairs", pairs,
                            options.pretest_retrieved,
                            PairPretester::Untested::kWholeImages,
                            min_num_inliers, num_features, matcher, &chosen,
                            &failed, stages)) {
    return false;
  }
  for (int round = 1; round <= options.transitive_iterations; ++round) {
    const ImageIdPairs expansion =
        ExpansionPairs(options, min_num_inliers, round, *database, chosen);
    chosen.Add(expansion);
    if (!MatchStage(colmap::StringPrintf("Expansion %d", round), expansion,
                    min_num_inliers, matcher, stages)) {
      return false;
    }
  }
  if (options.topup.min_partners == 0) return true;
  int num_weak = 0;
  const ImageIdPairs candidates = retrieval::TopUpCandidates(
      ranking.images, chosen.Verified(*database, min_num_inliers), options.topup,
      ranking.ranked,
      [&chosen, &failed](uint32_t a, uint32_t b) {
        return chosen.Contains(a, b) || failed.Contains(a, b);
      },
      &num_weak);
  colmap::PrintHeading1(colmap::StringPrintf(
      "Top-up: %d image(s) with fewer than %d verified partners%s; %zu new "
      "pairs among their %d most similar images",
      num_weak, options.topup.min_partners,
      options.topup.partner_ratio > 0
          ? colmap::StringPrintf(" and than %.2f x their partners' median",
                                 options.topup.partner_ratio)
                .c_str()
          : "",
      candidates.size(), options.topup.num_neighbors));
  return PretestAndMatchStage("Top-up", "the top-up pairs", candidates,
                              /*pretested=*/true, PairPretester::Untested::kNone,
                              min_num_inliers, num_features, matcher, &chosen,
                              &failed, stages);
}

// Whether this run learns its prior gate (retrieval/footprint.h): asked for,
// with the adaptive selection and the priors not off. Fixed top-N keeps the
// fixed gate, for comparisons (the OpenSfM-style rule).
bool LearnsGate(const VladHnswMatchingOptions& options) {
  return options.footprint.learn &&
         options.retrieval.selection.mode == retrieval::SelectionMode::kAdaptive &&
         options.retrieval.priors.use != retrieval::PriorUse::kOff;
}

// The retrieval's options for its first round: the narrow gate when
// learning, round (across_scale 1).
retrieval::PairRetrieverOptions FirstRoundOptions(
    const VladHnswMatchingOptions& options) {
  retrieval::PairRetrieverOptions first = options.retrieval;
  if (LearnsGate(options)) {
    first.priors.gate_spacings = options.footprint.core_spacings;
    first.priors.across_scale = 1;
  }
  return first;
}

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

// The first round of a learned gate: matches the narrow gate's `pairs`
// (unless `matcher` is null: retrieval only), then replaces them by the
// learned gate's (LearnGate), described in `learned`. False when
// interrupted (the pairs are then the first round's).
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

MatcherSummary RetrievalFigures(const DatabaseFeatureSource& source,
                                const retrieval::PairRetriever& retriever,
                                const bool codebook_read,
                                const retrieval::ImageIndexPairs& pairs,
                                const MpiSession& session) {
  MatcherSummary summary;
  summary.num_images = source.NumImages();
  summary.images_skipped = source.SkippedImages();
  summary.num_codebook_words = retriever.GetCodebook().NumWords();
  summary.codebook_read = codebook_read;
  summary.descriptor_dimension = static_cast<int>(retriever.GlobalDescriptors().cols());
  summary.pca = retriever.EffectivePcaOptions().Enabled();
  summary.index = IndexName(retriever.EffectiveIndexOptions().type);
  summary.num_retrieved_pairs = pairs.size();
  summary.pairs_per_image = retriever.NumPairsPerImage();
  for (const auto& curve : retriever.SampleCurves()) {
    summary.similarity_curves.push_back(
        {source.Image(curve.image).Name(), curve.scores, curve.fit.a,
         curve.fit.b, curve.cut, curve.kept});
  }
  summary.retrieval_seconds = retriever.Timings();
  summary.num_ranks = session.Size();
  if (retriever.PriorSummary()) summary.priors = *retriever.PriorSummary();
  return summary;
}

DatabaseCheckOptions CheckOptions(const VladHnswMatchingOptions& options) {
  DatabaseCheckOptions check;
  check.access = options.retrieval_only ? DatabaseAccess::kRead
                                        : DatabaseAccess::kWrite;
  check.lock_timeout = options.lock_timeout;
  // Matching reads every keypoint; retrieval validates the few it reads.
  check.check_keypoint_values = !options.retrieval_only;
  return check;
}

// Every rank but 0 of a distributed run: matches the blocks rank 0 sends.
int ServeMatching(const MpiSession& session,
                  const colmap::OptionManager& manager,
                  const VladHnswMatchingOptions& options) {
  // Ctrl-C on mpirun reaches every rank: this one finishes its block (rank 0
  // commits it) instead of dying with it.
  ScopedInterruptHandler interrupt_handler;
  ServeMpiJobs(session, ScratchMatchingJob(std::make_shared<ScratchMatcher>(
                            MatchingOptionsForThisBuild(
                                *manager.sift_matching, session),
                            options.matching)));
  return EXIT_SUCCESS;
}

int Run(const MpiSession& session, const colmap::OptionManager& manager,
        const VladHnswMatchingOptions& options) {
  colmap::Timer timer;
  timer.Start();
  ScopedInterruptHandler interrupt_handler;
  const colmap::SiftMatchingOptions sift_options =
      MatchingOptionsForThisBuild(*manager.sift_matching, session);
  // Created first: whatever ends this function ends the other ranks too.
  std::unique_ptr<MpiJobScheduler> scheduler;
  if (session.IsDistributed()) {
    scheduler = std::make_unique<MpiJobScheduler>(
        &session,
        ScratchMatchingJob(
            std::make_shared<ScratchMatcher>(sift_options, options.matching)));
    std::cout << "MPI: " << session.Size() << " ranks match, "
              << sift_options.num_threads
              << " thread(s) each; rank 0 retrieves and writes the database"
              << std::endl;
  }
  CheckColmapDatabaseTimed(*manager.database_path, CheckOptions(options));
  colmap::Database database(*manager.database_path);
  DatabaseFeatureSource source(&database);
  WarnAboutSkippedImages(source);
  CheckEnoughImages(source, options.retrieval);

  colmap::PrintHeading1("VLAD + HNSW match-pair retrieval");
  retrieval::PairRetriever retriever(FirstRoundOptions(options), &source,
                                     &ScopedInterruptHandler::Interrupted);
  retriever.SetProgress(RetrievalProgressLines());
  const bool had_codebook = LoadCodebook(options.codebook_path, &retriever);
  SetPriors(options, source, &retriever);
  retrieval::ImageIndexPairs pairs = retriever.Run();
  if (!had_codebook && !options.codebook_path.empty()) {
    SaveCodebook(options.codebook_path, retriever.GetCodebook());
  }

  const ScopedExitNote note(
      "matching stopped on the SQLite error above; every block committed "
      "before it is kept. 'database is locked': another program held the "
      "database longer than --VladHnswMatching.lock_timeout; 'disk is full': "
      "free space beside the database. Then run the same command again: it "
      "matches only the missing pairs.");
  const int min_num_inliers = sift_options.min_num_inliers;
  std::unique_ptr<MatchingJobMaker> job_maker;
  if (scheduler) {
    job_maker = std::make_unique<MatchingJobMaker>(*manager.database_path,
                                                   options.lock_timeout);
  }
  std::unique_ptr<PairMatcher> matcher;
  if (!options.retrieval_only) {
    matcher = std::make_unique<PairMatcher>(
        sift_options, options.matching, options.block_size, &database,
        &ScopedInterruptHandler::Interrupted, scheduler.get(), job_maker.get());
  }
  std::vector<MatchingStageFigures> stages;
  std::optional<LearnedGateFigures> learned;
  bool complete = true;
  // Only gated images learn and use the gate: without any (a survey of rig
  // cameras only), no first round.
  const retrieval::PriorGateSummary* gated = retriever.PriorSummary();
  if (LearnsGate(options) && gated && gated->active &&
      gated->num_usable > gated->num_rig) {
    complete = FirstRound(options, source, database, min_num_inliers,
                          matcher.get(), &retriever, &pairs, &learned, &stages);
  }
  ReportPriors(options, retriever.PriorSummary());
  MatcherSummary summary =
      RetrievalFigures(source, retriever, had_codebook, pairs, session);
  PrintRetrievalSummary(summary, retriever.GetCodebook().Dimension());
  if (options.retrieval_only && options.transitive_iterations > 0) {
    std::cout << "retrieval_only: the match list holds the retrieved pairs; the "
              << options.transitive_iterations
              << " match-graph expansion rounds need matching and are not run"
              << std::endl;
  }
  if (options.retrieval_only &&
      (options.pretest_retrieved || options.topup.min_partners > 0)) {
    std::cout << "retrieval_only: the pretest and the top-up are part of the "
                 "matching and are not run; the match list is not pretested"
              << std::endl;
  }
  if (complete && !options.match_list_path.empty()) {
    WriteMatchList(options.match_list_path, pairs, source);
  }
  summary.learned_gate = learned;
  if (complete && matcher) {
    complete = MatchPairs(options, ToImageIds(pairs, source), min_num_inliers,
                          RankingOf(retriever, source), &database, matcher.get(),
                          &stages);
  }
  summary.stages = std::move(stages);
  summary.complete = complete;
  summary.seconds = timer.ElapsedSeconds();
  if (!options.summary_path.empty()) {
    WriteSummaryFile(options.summary_path, MatcherSummaryJson(summary));
  }
  if (!options.report_path.empty()) {
    WriteReport(options.report_path, *manager.database_path, summary);
  }
  timer.PrintMinutes();
  if (!summary.complete) return ReportInterrupted(NumMatchedNow(summary.stages));
  return EXIT_SUCCESS;
}

}  // namespace

int RunVladHnswMatcher(int argc, char** argv) {
  colmap::OptionManager manager;
  VladHnswMatchingOptions options;
  manager.AddDatabaseOptions();
  manager.AddMatchingOptions();
  AddVladHnswMatchingOptions(&manager, &options);
  manager.Parse(argc, argv);
  if (!ParseModes(&options) ||
      !ReportOptionCheck(options.Check(), "VladHnswMatching",
                         "vlad_hnsw_matcher")) {
    return EXIT_FAILURE;
  }
  return RunReportingErrors([&] {
    const MpiSession session;
    if (!session.IsCoordinator()) return ServeMatching(session, manager, options);
    try {
      return Run(session, manager, options);
    } catch (const Stopped&) {
      std::cerr << "ERROR: interrupted before matching; nothing was written, "
                   "the database is as it was."
                << std::endl;
      return kExitInterrupted;
    }
  });
}

}  // namespace colmap_ext
