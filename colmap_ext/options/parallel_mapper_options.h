// Options of `colmap parallel_mapper` and their registration with COLMAP's
// OptionManager under the section "ParallelMapping" (the incremental mapper
// of each cluster keeps COLMAP's own "Mapper.*" options).
#pragma once

#include <string>

#include "parallel_sfm/parallel_mapper.h"
#include "retrieval/position_priors.h"
#include "colmap_ext/options/option_registry.h"
#include "util/option_manager.h"

namespace colmap_ext {

struct ParallelMapperCommandOptions {
  parallel_sfm::ParallelMapperOptions mapper;
  // Folder for the models (0/, 1/, ...); created if missing.
  std::string output_path;
  // Write into a non-empty output_path (its model folders are replaced).
  bool overwrite = false;
  // What this run does: all (default), or one stage on the workspace for a
  // batch scheduler: partition, cluster (one cluster, cluster_index), merge
  // (merge the stored clusters, refine, write the models).
  std::string stage = "all";
  // Partition of the view graph: spectral (Spectra normalized cut) or
  // metis (COLMAP's METIS); parsed into mapper.partition.method.
  std::string partition_method = "spectral";
  // Bundle adjustments of each cluster's mapper: light (fewer; the final
  // refinement adjusts the merged model) or colmap (the Mapper.* options as
  // given); parsed into mapper.mapping.ba_schedule.
  std::string cluster_ba_schedule = "light";
  // Models in metres on the map from the images' GPS priors: auto (when at
  // least half of the images have a usable one), on, off; parsed into
  // georeference_mode.
  std::string georeference = "auto";
  retrieval::PriorUse georeference_mode = retrieval::PriorUse::kAuto;
  // The cluster of stage cluster, 0 .. number of clusters - 1.
  int cluster_index = -1;
  // Folder of the finished stages (partition, cluster models) that a rerun
  // reuses; empty: output_path/workspace.
  std::string workspace_path;
  // Seconds to wait for a database lock that another process holds, >= 0.
  double lock_timeout = 60;
  // Folder of the quality report (report.html, with a copy of summary.json
  // when not output_path); empty: output_path.
  std::string report_path;
  // Write the quality report (colmap_ext/reporting/quality_report.h).
  bool write_report = true;

  [[nodiscard]] bool Check() const;
};

// Registers every field as --ParallelMapping.<name> with its default, and
// --output_path (required) and --overwrite.
void AddParallelMapperOptions(OptionRegistry* manager,
                              ParallelMapperCommandOptions* options);

// After parsing: the mode texts into the mapper's enums; false (with an
// ERROR naming the allowed values) for a text that names none.
[[nodiscard]] bool ParseModes(ParallelMapperCommandOptions* options);

}  // namespace colmap_ext
