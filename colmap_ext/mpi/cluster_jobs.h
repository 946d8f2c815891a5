// parallel_mapper's cluster stage on MPI ranks: rank 0 hands out the
// clusters of the stored partition, largest first, one job each; every rank
// (rank 0 too) maps its cluster and stores the model in the shared
// workspace, and returns its figures, which rank 0 logs.
#pragma once

#include <string>
#include <vector>

#include "colmap_ext/mpi/mpi_jobs.h"
#include "colmap_ext/mpi/mpi_session.h"
#include "colmap_ext/options/option_registry.h"
#include "colmap_ext/options/parallel_mapper_options.h"
#include "colmap_ext/reporting/run_summary.h"
#include "parallel_sfm/parallel_mapper.h"
#include "parallel_sfm/view_graph.h"
#include "util/option_manager.h"

namespace colmap_ext {

// A cluster job (its index) and its result (reused, images, registered,
// models, seconds), in the wire format of every MPI job (wire_format.h).
std::string EncodeClusterJob(int cluster);
int DecodeClusterJob(const std::string& job);
std::string EncodeClusterStage(
    const parallel_sfm::ParallelMapper::ClusterStageResult& result);

// Maps the clusters of the (stored) partition on all ranks, largest first,
// each stored in the workspace by the rank that mapped it; returns where each
// cluster came from. Throws Stopped when interrupted.
std::vector<ClusterOrigin> MapClustersOnRanks(
    const parallel_sfm::ViewGraph& graph, parallel_sfm::ParallelMapper* mapper,
    MpiJobScheduler* scheduler);

// A rank other than 0: maps the clusters it is sent until rank 0 ends the
// session, set up (SetUpMapping) at its first job.
int ServeMapping(const MpiSession& session, const colmap::OptionManager& manager,
                 const OptionRegistry& registry,
                 const ParallelMapperCommandOptions& options);

}  // namespace colmap_ext
