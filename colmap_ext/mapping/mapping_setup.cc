#include "colmap_ext/mapping/mapping_setup.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <stdexcept>

#include "base/database.h"
#include "colmap_ext/files/atomic_file.h"
#include "colmap_ext/files/interrupt.h"
#include "util/misc.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

// The options that change the partition or the cluster models, one
// "section.name=value" per line: COLMAP's (its ini, without the paths and
// the thread count) and ours of OptionScope::kStoredResults (those of the
// merge, the refinement and the report act after the workspace's stages,
// so a rerun with other values of them reuses every cluster).
std::string ResultOptionsText(const colmap::OptionManager& manager,
                              const OptionRegistry& ours) {
  const std::string tmp =
      TemporarySibling((fs::temp_directory_path() / "parallel_mapper.ini").string());
  manager.Write(tmp);
  const std::regex ignored("(database_path|image_path|Mapper\\.num_threads)=.*");
  std::ifstream file(tmp);
  std::string line, section, text;
  while (std::getline(file, line)) {
    if (!line.empty() && line[0] == '[') {
      section = line.substr(1, line.size() - 2) + ".";
    } else if (!std::regex_match(section + line, ignored)) {
      text += section + line + "\n";
    }
  }
  fs::remove(tmp);
  return text + ours.StoredResultsText();
}

DatabaseViewGraph ReadGraph(const colmap::OptionManager& manager,
                            const ParallelMapperCommandOptions& options) {
  colmap::PrintHeading1("Reading the view graph");
  DatabaseViewGraph view_graph = [&] {
    colmap::Database database(*manager.database_path);
    return ReadViewGraph(database, options.mapper.view_graph);
  }();
  std::cout << "  " << view_graph.image_names.size() << " images, "
            << view_graph.graph.Edges().size() << " edges (of "
            << view_graph.num_verified_pairs << " verified pairs)" << std::endl;
  if (view_graph.graph.Edges().empty()) {
    throw std::runtime_error(
        "the database has no image pairs with >= " +
        std::to_string(options.mapper.view_graph.min_num_inliers) +
        " verified inliers; run a matcher first (e.g. colmap vlad_hnsw_matcher)");
  }
  return view_graph;
}

std::string MappingFingerprintOf(const DatabaseViewGraph& view_graph,
                                 const colmap::OptionManager& manager,
                                 const OptionRegistry& registry) {
  return MappingFingerprint(view_graph.image_names, view_graph.graph,
                            ResultOptionsText(manager, registry));
}

}  // namespace

std::string WorkspacePath(const ParallelMapperCommandOptions& options) {
  return options.workspace_path.empty()
             ? (fs::path(options.output_path) / "workspace").string()
             : options.workspace_path;
}

MappingSetup SetUpMapping(const colmap::OptionManager& manager,
                          const OptionRegistry& registry,
                          const ParallelMapperCommandOptions& options,
                          const bool overwrite) {
  MappingSetup setup{ReadGraph(manager, options), {}, nullptr, nullptr};
  setup.priors = ChooseMappingPriors(setup.view_graph.image_names,
                                     setup.view_graph.tvec_priors,
                                     options.georeference_mode);
  std::cout << "  Position priors: " << setup.priors.decision << std::endl;
  setup.workspace = std::make_unique<MappingWorkspace>(
      WorkspacePath(options),
      MappingFingerprintOf(setup.view_graph, manager, registry),
      setup.view_graph.image_names, overwrite);
  setup.mapper = std::make_unique<parallel_sfm::ParallelMapper>(
      options.mapper, *manager.mapper, *manager.image_path,
      *manager.database_path, setup.view_graph.image_names,
      &ScopedInterruptHandler::Interrupted, setup.workspace.get());
  if (setup.priors.Used()) setup.mapper->SetPositionPriors(setup.priors.positions);
  return setup;
}


}  // namespace colmap_ext
