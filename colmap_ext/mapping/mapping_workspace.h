// parallel_mapper's workspace folder: the partition and each finished
// cluster's models, kept so that a rerun with the same inputs reuses them,
// and a manifest with a fingerprint of those inputs. Every file and folder
// appears complete or not at all (temporary name, then rename).
//
//   WORKSPACE/manifest.txt     format line + fingerprint
//   WORKSPACE/partition.txt    per cluster: a header line, then image names
//   WORKSPACE/cluster_K/       models 0/, 1/, ... (COLMAP binary) + stats.txt
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "parallel_sfm/stage_store.h"
#include "parallel_sfm/view_graph.h"

namespace colmap_ext {

// A hex fingerprint of what decides parallel_mapper's result: the images, the
// view graph's edges with their inlier counts, and `options_text` (the
// options that change the result, one per line).
std::string MappingFingerprint(const std::vector<std::string>& image_names,
                               const parallel_sfm::ViewGraph& graph,
                               const std::string& options_text);

// Throws std::runtime_error saying what is there and what to do when `path`
// exists and is not a folder parallel_mapper may use as its workspace: a
// file, or a folder holding anything but a workspace manifest and what the
// workspace writes beside it. A missing or empty folder passes. Reads only.
void CheckWorkspaceFolder(const std::string& path);

class MappingWorkspace : public parallel_sfm::StageStore {
 public:
  // A workspace at `path` for inputs with `fingerprint`; `image_names[v]`
  // names graph vertex v. Nothing is written until the first Save. A folder
  // that is not a workspace is refused (CheckWorkspaceFolder). A workspace of
  // other inputs is discarded when `overwrite`, else refused
  // (std::runtime_error saying what to do); with `overwrite` an existing
  // workspace is always discarded (recompute).
  MappingWorkspace(std::string path, std::string fingerprint,
                   std::vector<std::string> image_names, bool overwrite);

  // True when an earlier run of the same inputs left stages here.
  bool HasEarlierRun() const { return has_earlier_run_; }
  const std::string& Path() const { return path_; }

  std::optional<std::vector<parallel_sfm::Cluster>> LoadPartition() override;
  void SavePartition(const std::vector<parallel_sfm::Cluster>& clusters) override;
  std::optional<parallel_sfm::ClusterModels> LoadCluster(int index) override;
  // A failure to save is a WARNING (the cluster is mapped again next time),
  // not an error: the run itself has the result in memory.
  void SaveCluster(int index, const parallel_sfm::ClusterModels& result) override;

 private:
  void CreateWithManifest();

  const std::string path_;
  const std::string fingerprint_;
  const std::vector<std::string> image_names_;
  std::unordered_map<std::string, int> vertex_of_;
  bool has_earlier_run_ = false;
  // The manifest names these inputs (an earlier run's, or this run saved
  // its partition): what the folder holds may be loaded.
  bool holds_these_inputs_ = false;
};

}  // namespace colmap_ext
