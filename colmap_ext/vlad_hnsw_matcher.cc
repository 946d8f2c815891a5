#include "colmap_ext/vlad_hnsw_matcher.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include "base/database.h"
#include "colmap_ext/command_util.h"
#include "colmap_ext/database_check.h"
#include "colmap_ext/database_feature_source.h"
#include "colmap_ext/interrupt.h"
#include "colmap_ext/pair_matching.h"
#include "colmap_ext/vlad_hnsw_options.h"
#include "retrieval/transitive_pairs.h"
#include "util/misc.h"
#include "util/option_manager.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

bool Stop() { return ScopedInterruptHandler::Interrupted(); }

void WarnAboutSkippedImages(const DatabaseFeatureSource& source) {
  if (source.SkippedImages().empty()) return;
  std::cerr << "WARNING: " << source.SkippedImages().size()
            << " image(s) have no descriptors and are left out (first: "
            << source.SkippedImages().front()
            << "); run colmap feature_extractor on them to include them."
            << std::endl;
}

void CheckEnoughImages(const DatabaseFeatureSource& source,
                       retrieval::PairRetrieverOptions* options) {
  const int n = source.NumImages();
  if (n < 2) {
    throw std::runtime_error(
        "the database has " + std::to_string(n) +
        " image(s) with descriptors; retrieval needs at least 2. Run colmap "
        "feature_extractor on the images first.");
  }
  auto& selection = options->selection;
  if (selection.num_neighbors > n - 1) {
    std::cerr << "WARNING: " << selection.num_neighbors
              << " neighbours per image asked for, but the database has only "
              << n << " images: retrieving " << n - 1 << "." << std::endl;
  }
  if (selection.mode == "fixed" && selection.fixed_num_neighbors > n - 1) {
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

// Written to a temporary file first so that an existing file is never left
// half-written.
void SaveCodebook(const std::string& path, const retrieval::Codebook& codebook) {
  const std::string tmp = path + ".tmp";
  codebook.Write(tmp);
  std::filesystem::rename(tmp, path);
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
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::trunc);
    for (const auto& p : pairs) {
      file << source.Image(p.first).Name() << " "
           << source.Image(p.second).Name() << "\n";
    }
    if (!file) throw std::runtime_error("cannot write match list " + path);
  }
  std::filesystem::rename(tmp, path);
  std::cout << "Match list: " << pairs.size() << " pairs written to " << path
            << std::endl;
}

void PrintRetrievalSummary(const retrieval::PairRetriever& retriever,
                           const retrieval::ImageIndexPairs& pairs) {
  const auto& t = retriever.Timings();
  const auto& kept = retriever.NumPairsPerImage();
  const int n = static_cast<int>(kept.size());
  const auto [min_it, max_it] = std::minmax_element(kept.begin(), kept.end());
  std::cout << colmap::StringPrintf(
                   "Retrieval: %d images, %d pairs, %.1f pairs per image "
                   "(retrieved per image: min %d, max %d)\n"
                   "Elapsed: read %.3fs (within codebook and VLAD), codebook "
                   "%.3fs, VLAD %.3fs, index %.3fs, retrieval %.3fs",
                   n, static_cast<int>(pairs.size()),
                   n > 0 ? 2.0 * pairs.size() / n : 0.0, n ? *min_it : 0,
                   n ? *max_it : 0, t.read_seconds, t.codebook_seconds,
                   t.vlad_seconds, t.index_seconds, t.search_seconds)
            << std::endl;
}

colmap::SiftMatchingOptions MatchingOptionsForThisBuild(
    colmap::SiftMatchingOptions options) {
#if !defined(CUDA_ENABLED) && !defined(OPENGL_ENABLED)
  if (options.use_gpu) {
    std::cout << "Note: this colmap build has no GPU matcher; matching on the "
                 "CPU (SiftMatching.use_gpu ignored)."
              << std::endl;
    options.use_gpu = false;
  }
#endif
  return options;
}

void PrintMatchingSummary(const std::string& stage,
                          const PairMatchingSummary& summary,
                          const int min_num_inliers, const double seconds) {
  std::cout << colmap::StringPrintf(
                   "%s: %d pairs, %d already matched and skipped, %d "
                   "verified (>= %d inliers) in %.3fs",
                   stage.c_str(), static_cast<int>(summary.num_pairs),
                   static_cast<int>(summary.num_already_matched),
                   static_cast<int>(summary.num_verified), min_num_inliers,
                   seconds)
            << std::endl;
}

// One round of match-graph expansion; false when interrupted.
bool MatchTransitivePairs(const VladHnswMatchingOptions& options,
                          const int min_num_inliers, const int round,
                          colmap::Database* database, PairMatcher* matcher) {
  colmap::Timer timer;
  timer.Start();
  const auto tried = [database](uint32_t a, uint32_t b) {
    return database->ExistsInlierMatches(a, b);
  };
  const ImageIdPairs pairs = retrieval::TransitivePairs(
      ReadVerifiedPairs(*database, min_num_inliers),
      options.transitive_max_pairs_per_image, tried);
  colmap::PrintHeading1(colmap::StringPrintf(
      "Match-graph expansion [%d/%d]: %d pairs closing verified triangles",
      round, options.transitive_iterations, static_cast<int>(pairs.size())));
  const PairMatchingSummary summary = matcher->Match(pairs);
  if (summary.interrupted) return false;
  PrintMatchingSummary(colmap::StringPrintf("Expansion %d", round), summary,
                       min_num_inliers, timer.ElapsedSeconds());
  return true;
}

int MatchPairs(const colmap::SiftMatchingOptions& sift_options,
               const VladHnswMatchingOptions& options, const ImageIdPairs& pairs,
               colmap::Database* database) {
  colmap::Timer timer;
  timer.Start();
  colmap::PrintHeading1("Matching and verifying the retrieved pairs");
  PairMatcher matcher(MatchingOptionsForThisBuild(sift_options), database,
                      &Stop);
  const PairMatchingSummary summary = matcher.Match(pairs);
  bool interrupted = summary.interrupted;
  if (!interrupted) {
    PrintMatchingSummary("Matching", summary, sift_options.min_num_inliers,
                         timer.ElapsedSeconds());
  }
  for (int round = 1; round <= options.transitive_iterations && !interrupted;
       ++round) {
    interrupted = !MatchTransitivePairs(options, sift_options.min_num_inliers,
                                        round, database, &matcher);
  }
  if (interrupted) {
    std::cerr << "ERROR: interrupted; nothing was written, the database is "
                 "as it was. Run the command again to match."
              << std::endl;
    return kExitInterrupted;  // ~PairMatcher rolls back
  }
  matcher.Commit();
  return EXIT_SUCCESS;
}

int Run(const colmap::OptionManager& manager,
        const VladHnswMatchingOptions& options) {
  colmap::Timer timer;
  timer.Start();
  ScopedInterruptHandler interrupt_handler;
  CheckColmapDatabase(*manager.database_path);
  colmap::Database database(*manager.database_path);
  DatabaseFeatureSource source(&database);
  WarnAboutSkippedImages(source);
  retrieval::PairRetrieverOptions retrieval_options = options.retrieval;
  CheckEnoughImages(source, &retrieval_options);

  colmap::PrintHeading1("VLAD + HNSW match-pair retrieval");
  retrieval::PairRetriever retriever(retrieval_options, &source, &Stop);
  const bool had_codebook = LoadCodebook(options.codebook_path, &retriever);
  const retrieval::ImageIndexPairs pairs = retriever.Run();
  if (!had_codebook && !options.codebook_path.empty()) {
    SaveCodebook(options.codebook_path, retriever.GetCodebook());
  }
  PrintRetrievalSummary(retriever, pairs);
  if (!options.match_list_path.empty()) {
    WriteMatchList(options.match_list_path, pairs, source);
  }
  int status = EXIT_SUCCESS;
  if (!options.retrieval_only) {
    status = MatchPairs(*manager.sift_matching, options,
                        ToImageIds(pairs, source), &database);
  }
  timer.PrintMinutes();
  return status;
}

}  // namespace

int RunVladHnswMatcher(int argc, char** argv) {
  colmap::OptionManager manager;
  VladHnswMatchingOptions options;
  manager.AddDatabaseOptions();
  manager.AddMatchingOptions();
  AddVladHnswMatchingOptions(&manager, &options);
  manager.Parse(argc, argv);
  if (!ReportOptionCheck(options.Check(), "VladHnswMatching",
                         "vlad_hnsw_matcher")) {
    return EXIT_FAILURE;
  }
  return RunReportingErrors([&] {
    try {
      return Run(manager, options);
    } catch (const retrieval::Interrupted&) {
      std::cerr << "ERROR: interrupted before matching; nothing was written, "
                   "the database is as it was."
                << std::endl;
      return kExitInterrupted;
    }
  });
}

}  // namespace colmap_ext
