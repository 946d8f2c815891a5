#include "colmap_ext/commands/parallel_mapper_command.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "colmap_ext/files/atomic_file.h"
#include "colmap_ext/mpi/cluster_jobs.h"
#include "colmap_ext/commands/command_util.h"
#include "colmap_ext/database/database_check.h"
#include "colmap_ext/files/interrupt.h"
#include "colmap_ext/mapping/mapping_setup.h"
#include "colmap_ext/mapping/mapping_workspace.h"
#include "colmap_ext/mapping/model_output.h"
#include "colmap_ext/mpi/mpi_jobs.h"
#include "colmap_ext/mpi/mpi_session.h"
#include "colmap_ext/options/parallel_mapper_options.h"
#include "colmap_ext/reporting/quality_report.h"
#include "colmap_ext/files/run_paths.h"
#include "colmap_ext/reporting/run_summary.h"
#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

// Before any work: every path the run writes (colmap_ext/files/run_paths.h), the
// workspace folder (a workspace of ours, or new), and whatever output_path
// and the report folder hold under the names the run writes. True when
// output_path holds an earlier run's output (HoldsEarlierOutput).
[[nodiscard]] bool CheckPaths(const colmap::OptionManager& manager,
                              const ParallelMapperCommandOptions& options) {
  if (!fs::is_directory(*manager.image_path)) {
    throw std::runtime_error("--image_path " + *manager.image_path +
                             " is not a folder; pass the images' folder");
  }
  const std::string workspace = WorkspacePath(options);
  RunPaths paths{*manager.database_path,
                 *manager.image_path,
                 {{"--output_path", options.output_path, PathKind::kFolder},
                  {"--ParallelMapping.workspace_path", workspace,
                   PathKind::kFolder, /*cleared_by_command=*/true}}};
  const bool own_report_folder =
      !options.report_path.empty() &&
      !IsSamePath(options.report_path, options.output_path);
  if (own_report_folder) {
    paths.outputs.push_back(
        {"--ParallelMapping.report_path", options.report_path, PathKind::kFolder});
  }
  CheckRunPaths(paths);
  CheckWorkspaceFolder(workspace);
  const bool earlier_output = HoldsEarlierOutput(options.output_path, workspace);
  if (own_report_folder) {
    CheckReportFolder(options.report_path, "--ParallelMapping.report_path",
                      "parallel_mapper");
  }
  return earlier_output;
}

// Refuses an output folder with an earlier run's output (`earlier_output`,
// from CheckPaths) unless told to overwrite or resuming; removes the staging
// folder that a killed run leaves behind. Entries under other names than the
// run writes are left alone.
void PrepareOutput(const std::string& output_path, const bool earlier_output,
                   const bool allow_models) {
  fs::remove_all(StagingFolder(output_path));
  if (earlier_output && !allow_models) {
    throw std::runtime_error(
        "output_path " + output_path + " holds the models of an earlier run "
        "(of other inputs, or without its workspace); pass --overwrite 1 to "
        "replace them, or choose another --output_path");
  }
  fs::create_directories(output_path);
}

// COLMAP's mapper discards models smaller than Mapper.min_model_size, so
// smaller clusters could never yield a model.
void CheckClusterSizeIsWorkable(const ParallelMapperCommandOptions& options,
                                const colmap::IncrementalMapperOptions& mapper) {
  const auto& partition = options.mapper.partition;
  if (partition.max_cluster_size + partition.image_overlap <
      mapper.min_model_size) {
    throw std::runtime_error(
        "clusters of at most " +
        std::to_string(partition.max_cluster_size + partition.image_overlap) +
        " images (max_cluster_size + image_overlap) are smaller than "
        "Mapper.min_model_size (" + std::to_string(mapper.min_model_size) +
        "), so no cluster could give a model; raise "
        "--ParallelMapping.max_cluster_size");
  }
}

// A georeferenced model's centres against its priors, and the priors it
// rejected, named.
void PrintPriorFit(const parallel_sfm::PriorFit& fit) {
  if (!fit.georeferenced) {
    std::cout << "    not georeferenced: " << fit.num_priors
              << " registered images with a prior (3 needed)" << std::endl;
    return;
  }
  std::cout << colmap::StringPrintf(
                   "    georeferenced (ENU metres, georeference.txt): camera "
                   "centres to their priors RMS %.3f m east-north, %.3f m "
                   "height; %zu of %zu priors rejected",
                   fit.rms_horizontal, fit.rms_height, fit.num_rejected,
                   fit.num_priors)
            << std::endl;
  std::string names;
  for (const auto& r : fit.residuals) {
    if (!r.rejected) continue;
    names += colmap::StringPrintf(" %s (%.1f m)", r.image_name.c_str(),
                                  r.offset.norm());
  }
  if (!names.empty()) {
    std::cout << "    rejected priors (the image's GPS position is off by):"
              << names << std::endl;
  }
}

void PrintReport(const parallel_sfm::ParallelMapperReport& report,
                 const std::vector<colmap::Reconstruction>& models) {
  colmap::PrintHeading1("Parallel mapping summary");
  for (size_t i = 0; i < models.size(); ++i) {
    const auto& m = models[i];
    const std::string refinement =
        i < report.refinements.size()
            ? std::string(", final BA ") +
                  parallel_sfm::TieAdjustmentText(
                      report.refinements[i].tie_adjustment.outcome)
            : "";
    std::cout << colmap::StringPrintf(
                     "  Model %zu: %zu registered images, %zu points, mean track "
                     "length %.3f, mean reprojection error %.4f px%s",
                     i, m.NumRegImages(), m.NumPoints3D(),
                     m.ComputeMeanTrackLength(),
                     m.ComputeMeanReprojectionError(), refinement.c_str())
              << std::endl;
    if (i < report.prior_fits.size()) PrintPriorFit(report.prior_fits[i]);
  }
  if (!report.images_left_out.empty()) {
    std::cout << "  Images in no model (" << report.images_left_out.size()
              << "):";
    for (const auto& name : report.images_left_out) std::cout << " " << name;
    std::cout << std::endl;
  }
  std::cout << colmap::StringPrintf(
                   "Elapsed: partition %.3fs, cluster mapping %.3fs, merging "
                   "%.3fs, global BA %.3fs",
                   report.partition_seconds, report.mapping_seconds,
                   report.merge_seconds, report.refinement_seconds)
            << std::endl;
}

// report_path (default output_path)/report.html, with a copy of the summary
// when that is another folder.
void WriteReport(const ParallelMapperCommandOptions& options,
                 const std::string& database_path, const std::string& summary_path,
                 const MapperSummary& summary) {
  const fs::path folder =
      options.report_path.empty() ? options.output_path : options.report_path;
  try {
    fs::create_directories(folder);
    std::string shown = summary_path;
    if (!IsSamePath(folder.string(), options.output_path)) {
      shown = (folder / "summary.json").string();
      WriteSummaryFile(shown, MapperSummaryJson(summary));
    }
    WriteQualityReport({"mapper", database_path, options.output_path, shown,
                        (folder / "report.html").string()});
  } catch (const std::exception& error) {
    std::cerr << "WARNING: no quality report in " << folder << ": "
              << error.what() << "; the models are complete." << std::endl;
  }
}

// Under MPI: the scheduler of the cluster jobs, whose rank-0 jobs run on
// `*local_mapper` once it is set. Null in one process.
std::unique_ptr<MpiJobScheduler> MakeClusterScheduler(
    const MpiSession& session, const colmap::OptionManager& manager,
    const ParallelMapperCommandOptions& options,
    parallel_sfm::ParallelMapper** local_mapper) {
  if (!session.IsDistributed()) return nullptr;
  auto scheduler = std::make_unique<MpiJobScheduler>(
      &session, [local_mapper](const std::string& data) {
        return EncodeClusterStage(
            (*local_mapper)->RunClusterStage(DecodeClusterJob(data)));
      });
  if (options.stage != "all") {
    throw std::runtime_error(
        "--ParallelMapping.stage " + options.stage +
        " runs one stage for a batch scheduler without MPI; under mpirun "
        "leave it at 'all' (the ranks share the stages themselves)");
  }
  std::cout << "MPI: " << session.Size() << " ranks map clusters, "
            << manager.mapper->num_threads
            << " thread(s) each; rank 0 partitions, merges and refines"
            << std::endl;
  return scheduler;
}

// The paths, the database and the cluster size, before any work; whether
// output_path holds an earlier run's output.
bool CheckInputs(const colmap::OptionManager& manager,
                 const ParallelMapperCommandOptions& options) {
  const bool earlier_output = CheckPaths(manager, options);
  DatabaseCheckOptions check;
  check.lock_timeout = options.lock_timeout;
  check.check_keypoint_values = true;
  check.check_match_indices = true;
  CheckColmapDatabaseTimed(*manager.database_path, check);
  CheckClusterSizeIsWorkable(options, *manager.mapper);
  return earlier_output;
}

// A killed run leaves its half-written cluster folders and files under
// temporary names. Removed before any cluster is handed out, but not by
// stage cluster: a batch scheduler runs those jobs side by side.
void RemoveLeftovers(const MappingWorkspace& workspace,
                     const ParallelMapperCommandOptions& options) {
  if (options.stage == "cluster") return;
  const size_t removed = RemoveTemporarySiblings(workspace.Path()) +
                         RemoveTemporarySiblings(options.output_path, IsOutputName);
  if (removed > 0) {
    std::cout << "Workspace: removed " << removed
              << " half-written file(s) or folder(s) left by a killed run"
              << std::endl;
  }
}

// The models, then summary.json (a crash while the models are replaced
// leaves no summary rather than the last run's) and the report.
void WriteResults(const colmap::OptionManager& manager,
                  const OptionRegistry& registry,
                  const ParallelMapperCommandOptions& options,
                  const std::vector<colmap::Reconstruction>& models,
                  const colmap::Timer& timer, MapperSummary* summary) {
  const std::string summary_path =
      (fs::path(options.output_path) / "summary.json").string();
  fs::remove(summary_path);
  WriteModelsAtomically(
      options.output_path, models, [&](const std::string& folder) {
        WriteProjectIni(manager, registry, folder + "/project.ini");
        if (summary->priors != nullptr && summary->priors->origin) {
          WriteGeoreferenceFile(folder + "/georeference.txt",
                                *summary->priors->origin);
        }
      });
  PrintReport(*summary->report, models);
  std::cout << "Models written to " << options.output_path << std::endl;
  summary->seconds = timer.ElapsedSeconds();
  WriteSummaryFile(summary_path, MapperSummaryJson(*summary));
  if (options.write_report) {
    WriteReport(options, *manager.database_path, summary_path, *summary);
  }
}

int Run(const MpiSession& session, const colmap::OptionManager& manager,
        const OptionRegistry& registry,
        const ParallelMapperCommandOptions& options) {
  colmap::Timer timer;
  timer.Start();
  ScopedInterruptHandler interrupt_handler;
  // Created first: whatever ends this function ends the other ranks too.
  parallel_sfm::ParallelMapper* local_mapper = nullptr;
  const std::unique_ptr<MpiJobScheduler> scheduler =
      MakeClusterScheduler(session, manager, options, &local_mapper);
  const bool earlier_output = CheckInputs(manager, options);
  const ScopedExitNote note(
      "parallel_mapper stopped on the SQLite error above; no model was "
      "written to " + options.output_path + ". 'database is locked': another program "
      "held the database longer than --ParallelMapping.lock_timeout.");
  const MappingSetup setup =
      SetUpMapping(manager, registry, options, options.overwrite);
  const MappingWorkspace& workspace = *setup.workspace;
  parallel_sfm::ParallelMapper& mapper = *setup.mapper;
  const parallel_sfm::ViewGraph& graph = setup.view_graph.graph;
  PrepareOutput(options.output_path, earlier_output,
                options.overwrite || workspace.HasEarlierRun());
  std::cout << "Workspace: " << workspace.Path()
            << (workspace.HasEarlierRun() ? " (resuming an earlier run)" : "")
            << std::endl;
  RemoveLeftovers(workspace, options);
  if (options.stage == "partition") {
    const size_t n = mapper.RunPartitionStage(graph);
    std::cout << "Partition: " << n << " clusters in " << workspace.Path()
              << ". Next: one job per cluster (--ParallelMapping.stage cluster "
                 "--ParallelMapping.cluster_index 0 to " << n - 1
              << "), then --ParallelMapping.stage merge" << std::endl;
    return EXIT_SUCCESS;
  }
  if (options.stage == "cluster") {
    (void)mapper.RunClusterStage(options.cluster_index);
    return EXIT_SUCCESS;
  }
  MapperSummary summary;
  if (scheduler) {
    local_mapper = &mapper;
    summary.cluster_origins = MapClustersOnRanks(graph, &mapper, scheduler.get());
  }
  const std::vector<colmap::Reconstruction> models = mapper.Run(graph);
  if (models.empty()) {
    throw std::runtime_error(
        "no cluster could be reconstructed; check the matches (colmap "
        "mapper on the same database shows why) or raise max_cluster_size");
  }
  summary.num_images = graph.NumVertices();
  summary.num_edges = graph.Edges().size();
  summary.num_ranks = session.Size();
  summary.report = &mapper.Report();
  summary.priors = &setup.priors;
  summary.models = &models;
  WriteResults(manager, registry, options, models, timer, &summary);
  timer.PrintMinutes();
  return EXIT_SUCCESS;
}

// parallel_mapper's defaults for COLMAP's own Mapper.* options, set before
// they are registered so that -h shows them and each can still be given.
// The clusters' incremental mappers run COLMAP's global BA whenever a model
// has grown by 10 % (images or points) and refine it up to 5 times; that was
// 57 % of hierarchical_mapper's cluster time on a 1,000-image survey. Here a
// global BA of all images on tie points follows the merge, so the clusters
// run it at every 30 % of growth and refine it at most twice.
void SetClusterMapperDefaults(colmap::IncrementalMapperOptions* mapper) {
  mapper->ba_global_images_ratio = 1.3;
  mapper->ba_global_points_ratio = 1.3;
  mapper->ba_global_max_refinements = 2;
}

}  // namespace

int RunParallelMapper(int argc, char** argv) {
  colmap::OptionManager manager;
  ParallelMapperCommandOptions options;
  manager.AddRandomOptions();  // --random_seed, as COLMAP's mapper
  manager.AddDatabaseOptions();
  manager.AddImageOptions();
  SetClusterMapperDefaults(manager.mapper.get());
  manager.AddMapperOptions();
  OptionRegistry registry(&manager);
  AddParallelMapperOptions(&registry, &options);
  if (!CheckDatabaseArgument(argc, argv)) return EXIT_FAILURE;
  manager.Parse(argc, argv);
  if (!ParseModes(&options) ||
      !ReportOptionCheck(options.Check(), "ParallelMapping", "parallel_mapper")) {
    return EXIT_FAILURE;
  }
  return RunReportingErrors([&] {
    const MpiSession session;
    if (session.IsDistributed()) {
      manager.mapper->num_threads =
          session.ThreadsPerRank(manager.mapper->num_threads);
    }
    // A cluster per worker: one per rank under MPI, else this process's.
    options.mapper.partition.min_num_clusters =
        session.IsDistributed() ? session.Size()
                                : options.mapper.mapping.NumWorkers();
    if (!session.IsCoordinator()) {
      return ServeMapping(session, manager, registry, options);
    }
    try {
      return Run(session, manager, registry, options);
    } catch (const Stopped&) {
      std::cerr << "ERROR: interrupted; no model was written to "
                << options.output_path << " and the database is unchanged. "
                   "Clusters mapped so far are kept in the workspace: run the "
                   "same command again to continue."
                << std::endl;
      return kExitInterrupted;
    }
  });
}

}  // namespace colmap_ext
