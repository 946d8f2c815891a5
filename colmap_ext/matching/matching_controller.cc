#include "colmap_ext/matching/matching_controller.h"

#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <utility>

#include "colmap_ext/files/atomic_file.h"
#include "colmap_ext/files/interrupt.h"
#include "colmap_ext/reporting/retrieval_log.h"
#include "util/misc.h"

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
bool LoadCodebook(const std::string& path, const int num_words,
                  retrieval::PairRetriever* retriever) {
  if (path.empty() || !std::filesystem::exists(path)) return false;
  retrieval::Codebook codebook = retrieval::Codebook::Read(path);
  if (codebook.Dimension() != 128) {
    throw std::runtime_error("codebook " + path + " has words of dimension " +
                     std::to_string(codebook.Dimension()) +
                     ", SIFT descriptors have 128; pass another "
                     "--VladHnswMatching.codebook_path to train a new one");
  }
  if (codebook.NumWords() != num_words) {
    throw std::runtime_error(
        "codebook " + path + " has " + std::to_string(codebook.NumWords()) +
        " words, but --VladHnswMatching.num_words is " +
        std::to_string(num_words) + "; pass --VladHnswMatching.num_words " +
        std::to_string(codebook.NumWords()) + " to reuse it, or another "
        "--VladHnswMatching.codebook_path to train " +
        std::to_string(num_words) + " words into");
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
    const std::string why =
        summary->num_usable < 2
            ? std::to_string(summary->num_usable) + " of " +
                  std::to_string(summary->num_images) +
                  " images have a usable position prior (at least 2 needed)"
            : "the " + std::to_string(summary->num_usable) +
                  " usable priors lie at fewer than 3 distinct positions, too "
                  "few to measure the survey's spacing";
    throw std::runtime_error(
        "--VladHnswMatching.use_priors on, but " + why +
        "; give the images GPS (EXIF, or the database's prior_tx/ty/tz) or "
        "use --VladHnswMatching.use_priors auto or off");
  }
}

void SaveCodebook(const std::string& path, const retrieval::Codebook& codebook) {
  WriteFileAtomically(path, [&](std::ostream& file) { codebook.Write(&file); });
  std::cout << "Codebook: written to " << path << std::endl;
}

// COLMAP's matches_importer reads a match list line by line, splits it at
// the first space and trims each name, and skips lines that begin with '#':
// a name it would read otherwise cannot be written.
void CheckNamesFitMatchList(const std::string& match_list_path,
                            const DatabaseFeatureSource& source) {
  if (match_list_path.empty()) return;
  int num_bad = 0;
  std::string first;
  for (int i = 0; i < source.NumImages(); ++i) {
    const std::string& name = source.Image(i).Name();
    const bool bad = name.find_first_of(" \t\r\n\v\f") != std::string::npos ||
                     (!name.empty() && name.front() == '#');
    if (bad && num_bad++ == 0) first = name;
  }
  if (num_bad == 0) return;
  throw std::runtime_error(
      std::to_string(num_bad) + " image name(s) (first: '" + first +
      "') hold white space or begin with '#', which the match list of "
      "--VladHnswMatching.match_list_path cannot hold: colmap "
      "matches_importer splits each line at its first space and skips lines "
      "that begin with '#'. Rename those images (and extract their features "
      "again), or leave match_list_path empty and match into the database");
}

const char* IndexName(const retrieval::IndexType type) {
  return type == retrieval::IndexType::kHnsw ? "hnsw" : "exact";
}

MatcherSummary RetrievalFigures(const DatabaseFeatureSource& source,
                                const retrieval::PairRetriever& retriever,
                                const bool codebook_read,
                                const retrieval::ImageIndexPairs& pairs) {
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
  if (retriever.PriorSummary()) summary.priors = *retriever.PriorSummary();
  return summary;
}

}  // namespace

MatchingController::MatchingController(
    const VladHnswMatchingOptions& options,
    const colmap::SiftMatchingOptions& sift_options, colmap::Database* database,
    PairMatcherFactory make_matcher)
    : options_(options),
      min_num_inliers_(sift_options.min_num_inliers),
      database_(database),
      make_matcher_(std::move(make_matcher)),
      source_(database),
      retriever_(options.retrieval, &source_, &ScopedInterruptHandler::Interrupted) {}

MatcherSummary MatchingController::Run() {
  CheckImages();
  const retrieval::ImageIndexPairs pairs = Retrieve();
  if (!options_.retrieval_only) matcher_ = make_matcher_();
  MatcherSummary summary = ReportRetrieval(pairs);
  if (!options_.match_list_path.empty()) WriteMatchList(pairs);
  summary.complete = true;
  if (matcher_) {
    MatchingState state;
    summary.complete = Match(pairs, &state);
    summary.stages = std::move(state.stages);
  }
  return summary;
}

void MatchingController::CheckImages() const {
  WarnAboutSkippedImages(source_);
  CheckEnoughImages(source_, options_.retrieval);
  CheckNamesFitMatchList(options_.match_list_path, source_);
}

retrieval::ImageIndexPairs MatchingController::Retrieve() {
  retriever_.SetProgress(RetrievalProgressLines());
  codebook_read_ = LoadCodebook(options_.codebook_path,
                                options_.retrieval.codebook.num_words, &retriever_);
  SetPriors(options_, source_, &retriever_);
  colmap::PrintHeading1("VLAD + HNSW match-pair retrieval");
  retrieval::ImageIndexPairs pairs = retriever_.Run();
  if (!codebook_read_ && !options_.codebook_path.empty()) {
    SaveCodebook(options_.codebook_path, retriever_.GetCodebook());
  }
  return pairs;
}

MatcherSummary MatchingController::ReportRetrieval(
    const retrieval::ImageIndexPairs& pairs) const {
  ReportPriors(options_, retriever_.PriorSummary());
  MatcherSummary summary = RetrievalFigures(source_, retriever_, codebook_read_, pairs);
  PrintRetrievalSummary(summary, retriever_.GetCodebook().Dimension());
  if (pairs.empty()) {
    std::cerr << "WARNING: the retrieval kept no image pair"
              << (options_.retrieval_only ? "" : "; nothing is matched")
              << ". Check the priors line above; --VladHnswMatching.use_priors "
                 "off or --VladHnswMatching.selection fixed keep pairs by VLAD "
                 "alone."
              << std::endl;
  }
  if (options_.retrieval_only && options_.expansion_rounds > 0) {
    std::cout << "retrieval_only: the match list holds the retrieved pairs; the "
              << options_.expansion_rounds
              << " match-graph expansion rounds need matching and are not run"
              << std::endl;
  }
  if (options_.retrieval_only &&
      (options_.pretest_retrieved || options_.topup.min_partners > 0)) {
    std::cout << "retrieval_only: the pretest and the top-up are part of the "
                 "matching and are not run; the match list is not pretested"
              << std::endl;
  }
  return summary;
}

void MatchingController::WriteMatchList(
    const retrieval::ImageIndexPairs& pairs) const {
  WriteFileAtomically(options_.match_list_path, [&](std::ostream& file) {
    for (const auto& p : pairs) {
      file << source_.Image(p.first).Name() << " "
           << source_.Image(p.second).Name() << "\n";
    }
  });
  std::cout << "Match list: " << pairs.size() << " pairs written to "
            << options_.match_list_path << std::endl;
}

bool MatchingController::Match(const retrieval::ImageIndexPairs& pairs,
                               MatchingState* state) {
  PairMatcher* matcher = matcher_.get();
  if (!MatchRetrievedPairs(options_, ToImageIds(pairs, source_), min_num_inliers_,
                           matcher, state)) {
    return false;
  }
  // The rounds every image takes, then follow-ups while a round still gives
  // images strong partners (none without expansion).
  const int last_round =
      options_.expansion_rounds == 0
          ? 0
          : options_.expansion_rounds + options_.expansion.max_follow_up_rounds;
  for (int round = 1; round <= last_round; ++round) {
    if (round > options_.expansion_rounds && state->gaining.empty()) break;
    if (!ExpandMatchGraph(options_, round, min_num_inliers_, *database_, matcher,
                          state)) {
      return false;
    }
  }
  return TopUpWeakImages(options_, min_num_inliers_, RankingOf(retriever_, source_),
                         *database_, matcher, state);
}

}  // namespace colmap_ext
