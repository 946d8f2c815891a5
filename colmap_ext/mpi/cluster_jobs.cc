#include "colmap_ext/mpi/cluster_jobs.h"

#include <iostream>
#include <optional>
#include <stdexcept>

#include "colmap_ext/database/database_check.h"
#include "colmap_ext/files/interrupt.h"
#include "colmap_ext/mapping/mapping_setup.h"
#include "colmap_ext/mpi/wire_format.h"
#include "common/progress.h"
#include "common/stop.h"
#include "util/misc.h"

namespace colmap_ext {
namespace {

// A cluster job's result as rank 0 reads it back.
struct ClusterStageFigures {
  bool reused = false;
  size_t images = 0, registered = 0, models = 0;
  double seconds = 0;
};

ClusterStageFigures DecodeClusterStage(const std::string& result) {
  ByteReader reader(result);
  ClusterStageFigures r;
  r.reused = reader.Get<uint8_t>() != 0;
  r.images = reader.Get<uint64_t>();
  r.registered = reader.Get<uint64_t>();
  r.models = reader.Get<uint64_t>();
  r.seconds = reader.Get<double>();
  if (!reader.AtEnd()) {
    throw std::runtime_error("a malformed cluster result from an MPI rank");
  }
  return r;
}

// `progress`: the [done/total] clusters and the time left (common/progress.h).
void PrintClusterStage(const int cluster, const ClusterStageFigures& r,
                       const int rank, const std::string& progress) {
  std::cout << colmap::StringPrintf(
                   "Cluster %d on rank %d: %s%zu images, %zu registered in %zu "
                   "model(s), %.1fs%s; ",
                   cluster + 1, rank, r.reused ? "reused, " : "", r.images,
                   r.registered, r.models, r.seconds,
                   r.models == 0 ? "  -- FAILED to reconstruct" : "")
            << progress << std::endl;
}

// A rank other than 0: maps the clusters it is sent, set up at its first job.
class ClusterJobs {
 public:
  ClusterJobs(const colmap::OptionManager& manager,
              const OptionRegistry& registry,
              const ParallelMapperCommandOptions& options)
      : manager_(manager), registry_(registry), options_(options) {}

  std::string operator()(const std::string& data) {
    if (!setup_) {
      setup_ = SetUpMapping(manager_, registry_, options_, /*overwrite=*/false);
    }
    return EncodeClusterStage(setup_->mapper->RunClusterStage(DecodeClusterJob(data)));
  }

 private:
  const colmap::OptionManager& manager_;
  const OptionRegistry& registry_;
  const ParallelMapperCommandOptions& options_;
  std::optional<MappingSetup> setup_;
};

}  // namespace

std::string EncodeClusterJob(const int cluster) {
  ByteWriter writer;
  writer.Put<uint32_t>(static_cast<uint32_t>(cluster));
  return std::move(writer).Bytes();
}

int DecodeClusterJob(const std::string& job) {
  ByteReader reader(job);
  const auto cluster = reader.Get<uint32_t>();
  if (!reader.AtEnd()) throw std::runtime_error("a malformed cluster job");
  return static_cast<int>(cluster);
}

std::string EncodeClusterStage(
    const parallel_sfm::ParallelMapper::ClusterStageResult& r) {
  ByteWriter writer;
  writer.Put<uint8_t>(r.reused ? 1 : 0);
  writer.Put<uint64_t>(r.stats.num_images);
  writer.Put<uint64_t>(r.stats.num_registered);
  writer.Put<uint64_t>(r.stats.num_models);
  writer.Put<double>(r.stats.seconds);
  return std::move(writer).Bytes();
}

std::vector<ClusterOrigin> MapClustersOnRanks(
    const parallel_sfm::ViewGraph& graph, parallel_sfm::ParallelMapper* mapper,
    MpiJobScheduler* scheduler) {
  const std::vector<parallel_sfm::Cluster> clusters = mapper->PartitionScene(graph);
  std::vector<size_t> sizes;
  for (const auto& cluster : clusters) sizes.push_back(cluster.images.size());
  const std::vector<int> order = parallel_sfm::LargestFirst(sizes);
  std::vector<ClusterOrigin> origins(clusters.size());
  colmap::PrintHeading1("Mapping the clusters on the MPI ranks");
  // The time left: the images mapped so far at the rate so far; a cluster
  // reused from the workspace is no work of this run.
  size_t images_total = 0;
  for (const size_t size : sizes) images_total += size;
  ProgressMeter progress(order.size(), images_total);
  const bool finished = scheduler->Run(
      static_cast<int>(order.size()),
      [&](const int job, int) { return EncodeClusterJob(order[job]); },
      [&](const int job, const std::string& result, const int rank) {
        const ClusterStageFigures stage = DecodeClusterStage(result);
        progress.Finish(sizes[order[job]], stage.reused);
        PrintClusterStage(order[job], stage, rank,
                          progress.Count() + " " + progress.Text());
        origins[order[job]] = {rank, stage.reused};
      },
      &ScopedInterruptHandler::Interrupted);
  const MpiJobStats& stats = scheduler->Stats();
  std::cout << colmap::StringPrintf(
                   "MPI: %zu clusters in %.1fs; rank 0 busy %.1fs (the models "
                   "travel through the workspace folder)",
                   stats.num_jobs, stats.seconds, stats.busy_seconds)
            << std::endl;
  if (!finished) throw Stopped();
  return origins;
}

int ServeMapping(const MpiSession& session, const colmap::OptionManager& manager,
                 const OptionRegistry& registry,
                 const ParallelMapperCommandOptions& options) {
  ScopedInterruptHandler interrupt_handler;
  // Rank 0 checks the database; the others read it too (the view graph, each
  // cluster's matches) and must wait for locks as it does.
  UseColmapConnectionSettings(options.lock_timeout);
  ClusterJobs jobs(manager, registry, options);
  ServeMpiJobs(session, [&jobs](const std::string& data) {
    try {
      return jobs(data);
    } catch (const Stopped&) {
      throw std::runtime_error("interrupted");
    }
  });
  return EXIT_SUCCESS;
}


}  // namespace colmap_ext
