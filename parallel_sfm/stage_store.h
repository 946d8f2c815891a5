// Where ParallelMapper keeps its finished stages so that a rerun after a
// crash, a kill or Ctrl-C reuses them: the partition, and each cluster's
// models as soon as that cluster is mapped. The on-disk workspace is
// colmap_ext/mapping/mapping_workspace.h; without a store every run starts afresh.
#pragma once

#include <optional>
#include <vector>

#include "parallel_sfm/cluster_mapper.h"
#include "parallel_sfm/partition.h"

namespace colmap_ext {
namespace parallel_sfm {

class StageStore {
 public:
  virtual ~StageStore() = default;

  // The partition of an earlier run with the same inputs, if any.
  virtual std::optional<std::vector<Cluster>> LoadPartition() = 0;
  virtual void SavePartition(const std::vector<Cluster>& clusters) = 0;

  // Cluster `index`'s result of an earlier run (possibly a failure: no
  // models), if it finished.
  virtual std::optional<ClusterModels> LoadCluster(int index) = 0;
  // Called from the mapping workers, once per finished cluster; must be
  // thread-safe across different indices.
  virtual void SaveCluster(int index, const ClusterModels& result) = 0;
};

}  // namespace parallel_sfm
}  // namespace colmap_ext
