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
#include "colmap_ext/matching/matching_controller.h"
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

// What an SQLite exit while matching (COLMAP's wrapper exits) means.
std::string MatchingExitNote() {
  return "matching stopped on the SQLite error above, which names its cause; "
         "every block committed before it is kept. 'database is locked': "
         "another program held the database longer than "
         "--VladHnswMatching.lock_timeout; 'disk is full': free space beside "
         "the database; 'readonly database': the database or its folder was "
         "made read-only during the run, make it writable. Then run the same "
         "command again: it matches only the missing pairs.";
}

// The first line of report_path/project.ini (model_output.h's
// IsOwnFileOrMissing knows it as ours).
std::string ProjectIniHeader() {
  return "# written by colmap vlad_hnsw_matcher: the options of this run "
         "(colmap vlad_hnsw_matcher --project_path FILE runs them again)";
}

int Run(const MpiSession& session, const colmap::OptionManager& manager,
        const OptionRegistry& registry, const VladHnswMatchingOptions& options) {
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
                      "vlad_hnsw_matcher", /*with_project_ini=*/true);
  }
  CheckColmapDatabaseTimed(*manager.database_path, CheckOptions(options));
  colmap::Database database(*manager.database_path);
  // Once the retrieval is done: the note for an SQLite exit while matching,
  // and the matcher (its blocks handed to the ranks under MPI).
  std::optional<ScopedExitNote> note;
  std::unique_ptr<MatchingJobMaker> job_maker;
  const auto make_matcher = [&]() {
    note.emplace(MatchingExitNote());
    if (scheduler) {
      job_maker = std::make_unique<MatchingJobMaker>(*manager.database_path,
                                                     options.lock_timeout);
    }
    return std::make_unique<PairMatcher>(
        sift_options, options.matching, options.block_size, &database,
        &ScopedInterruptHandler::Interrupted, scheduler.get(), job_maker.get());
  };
  MatcherSummary summary =
      MatchingController(options, sift_options, &database, make_matcher).Run();
  summary.num_ranks = session.Size();
  summary.seconds = timer.ElapsedSeconds();
  if (!options.summary_path.empty()) {
    WriteSummaryFile(options.summary_path, MatcherSummaryJson(summary));
  }
  if (!options.report_path.empty()) {
    WriteReport(options.report_path, *manager.database_path, summary);
    WriteProjectIni(manager, registry,
                    (std::filesystem::path(options.report_path) / "project.ini").string(),
                    ProjectIniHeader());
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
  OptionRegistry registry(&manager);
  AddVladHnswMatchingOptions(&registry, &options);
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
      return Run(session, manager, registry, options);
    } catch (const Stopped&) {
      std::cerr << "ERROR: interrupted before matching; nothing was written, "
                   "the database is as it was."
                << std::endl;
      return kExitInterrupted;
    }
  });
}

}  // namespace colmap_ext
