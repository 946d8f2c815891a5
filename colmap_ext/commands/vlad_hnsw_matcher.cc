#include "colmap_ext/commands/vlad_hnsw_matcher.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>

#include "base/database.h"
#include "colmap_ext/files/atomic_file.h"
#include "colmap_ext/commands/command_util.h"
#include "colmap_ext/database/database_check.h"
#include "colmap_ext/database/database_feature_source.h"
#include "colmap_ext/files/interrupt.h"
#include "colmap_ext/matching/matching_stages.h"
#include "colmap_ext/mpi/mpi_jobs.h"
#include "colmap_ext/mpi/mpi_session.h"
#include "colmap_ext/matching/pair_matching.h"
#include "colmap_ext/reporting/quality_report.h"
#include "colmap_ext/reporting/retrieval_log.h"
#include "colmap_ext/files/run_paths.h"
#include "colmap_ext/reporting/run_summary.h"
#include "colmap_ext/mpi/scratch_matcher.h"
#include "colmap_ext/options/vlad_hnsw_options.h"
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

const char* IndexName(const retrieval::IndexType type) {
  return type == retrieval::IndexType::kHnsw ? "hnsw" : "exact";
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

// report_path/summary.json and report.html (colmap_ext/reporting/quality_report.h).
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

// Every file the run writes, for the check before any work.
RunPaths MatcherPaths(const std::string& database_path,
                      const VladHnswMatchingOptions& options) {
  const std::string section = "--VladHnswMatching.";
  return {database_path,
          "",
          {{section + "codebook_path", options.codebook_path, PathKind::kFile},
           {section + "match_list_path", options.match_list_path, PathKind::kFile},
           {section + "summary_path", options.summary_path, PathKind::kFile},
           {section + "report_path", options.report_path, PathKind::kFolder}}};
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
  CheckRunPaths(MatcherPaths(*manager.database_path, options));
  if (!options.report_path.empty()) {
    CheckReportFolder(options.report_path, "--VladHnswMatching.report_path",
                      "vlad_hnsw_matcher");
  }
  CheckColmapDatabaseTimed(*manager.database_path, CheckOptions(options));
  colmap::Database database(*manager.database_path);
  DatabaseFeatureSource source(&database);
  WarnAboutSkippedImages(source);
  CheckEnoughImages(source, options.retrieval);
  CheckNamesFitMatchList(options.match_list_path, source);

  retrieval::PairRetriever retriever(options.retrieval, &source,
                                     &ScopedInterruptHandler::Interrupted);
  retriever.SetProgress(RetrievalProgressLines());
  const bool had_codebook =
      LoadCodebook(options.codebook_path,
                   options.retrieval.codebook.num_words, &retriever);
  SetPriors(options, source, &retriever);
  colmap::PrintHeading1("VLAD + HNSW match-pair retrieval");
  retrieval::ImageIndexPairs pairs = retriever.Run();
  if (!had_codebook && !options.codebook_path.empty()) {
    SaveCodebook(options.codebook_path, retriever.GetCodebook());
  }

  const ScopedExitNote note(
      "matching stopped on the SQLite error above, which names its cause; "
      "every block committed before it is kept. 'database is locked': "
      "another program held the database longer than "
      "--VladHnswMatching.lock_timeout; 'disk is full': free space beside "
      "the database; 'readonly database': the database or its folder was "
      "made read-only during the run, make it writable. Then run the same "
      "command again: it matches only the missing pairs.");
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
  bool complete = true;
  ReportPriors(options, retriever.PriorSummary());
  MatcherSummary summary =
      RetrievalFigures(source, retriever, had_codebook, pairs, session);
  PrintRetrievalSummary(summary, retriever.GetCodebook().Dimension());
  if (pairs.empty()) {
    std::cerr << "WARNING: the retrieval kept no image pair"
              << (options.retrieval_only ? "" : "; nothing is matched")
              << ". Check the priors line above; --VladHnswMatching.use_priors "
                 "off or --VladHnswMatching.selection fixed keep pairs by VLAD "
                 "alone."
              << std::endl;
  }
  if (options.retrieval_only && options.expansion_rounds > 0) {
    std::cout << "retrieval_only: the match list holds the retrieved pairs; the "
              << options.expansion_rounds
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
  if (!CheckDatabaseArgument(argc, argv)) return EXIT_FAILURE;
  manager.Parse(argc, argv);
  // The retrieval's threads are the matcher's (rank 0 retrieves alone).
  options.retrieval.num_threads = manager.sift_matching->num_threads;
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
