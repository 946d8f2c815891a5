// What each rank of `colmap parallel_mapper` maps clusters with: the view
// graph read from the database, the workspace that keeps the stages (keyed
// by that graph and by the options that change the partition or the
// clusters' models, so a rerun with other values starts anew), and a
// parallel_sfm::ParallelMapper on both.
#pragma once

#include <memory>
#include <string>

#include "colmap_ext/mapping/mapping_priors.h"
#include "colmap_ext/mapping/mapping_workspace.h"
#include "colmap_ext/options/option_registry.h"
#include "colmap_ext/options/parallel_mapper_options.h"
#include "colmap_ext/database/view_graph_reader.h"
#include "parallel_sfm/parallel_mapper.h"
#include "util/option_manager.h"

namespace colmap_ext {

struct MappingSetup {
  DatabaseViewGraph view_graph;
  // The GPS priors that georeference the models (given to the mapper).
  MappingPriors priors;
  std::unique_ptr<MappingWorkspace> workspace;
  std::unique_ptr<parallel_sfm::ParallelMapper> mapper;
};

// The workspace folder: ParallelMapping.workspace_path, by default
// output_path/workspace.
std::string WorkspacePath(const ParallelMapperCommandOptions& options);

// Reads the view graph (throws when it has no edge) and the priors, and
// opens the workspace and the mapper on them. Rank 0 makes the workspace (`overwrite` clears it);
// the other ranks open the one rank 0 made.
MappingSetup SetUpMapping(const colmap::OptionManager& manager,
                          const OptionRegistry& registry,
                          const ParallelMapperCommandOptions& options,
                          bool overwrite);

}  // namespace colmap_ext
