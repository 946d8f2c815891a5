// Incremental mapping of the clusters in parallel with COLMAP's
// IncrementalMapperController, each restricted to its cluster's images; the
// thread budget is split across workers as in COLMAP's hierarchical_mapper,
// and the largest clusters start first.
#pragma once

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "base/reconstruction.h"
#include "common/stop.h"
#include "controllers/incremental_mapper.h"

namespace colmap_ext {
namespace parallel_sfm {

// How each cluster's COLMAP mapper schedules its bundle adjustments.
enum class ClusterBundleSchedule {
  // The Mapper.* options as given: stock mapper's schedule.
  kColmap,
  // Fewer: a global BA only when the model has tripled in images or points
  // since the last one, one round of it, and one local BA per registered
  // image, stopped when an iteration lowers its cost by less than 0.1 %;
  // the final refinement (global_refinement.h) adjusts all cameras of the
  // merged model together afterwards anyway. (The global BAs keep COLMAP's
  // stopping rule: stopped at 0.1 % too, a 1,000-image survey ended with
  // its camera centres 0.94 m from the truth instead of 0.03 m.)
  kLight,
};

// The Mapper.* options a cluster's mapper runs with under `schedule`: the
// given ones, or for kLight the global BA ratios raised to at least 3, the
// local and global refinement rounds lowered to at most 1 and the local
// BA's function tolerance raised to at least 1e-3.
colmap::IncrementalMapperOptions ScheduledMapperOptions(
    ClusterBundleSchedule schedule, colmap::IncrementalMapperOptions options);

struct ClusterMappingOptions {
  // Clusters mapped at the same time; <= 0: min(clusters, cores, 8).
  int num_workers = -1;
  // Initialisation trials of each cluster's mapper (hierarchical_mapper: 10).
  int init_num_trials = 10;
  // The bundle adjustments of each cluster's mapper.
  ClusterBundleSchedule ba_schedule = ClusterBundleSchedule::kLight;

  // The clusters mapped at once when there are enough of them: num_workers,
  // or for <= 0 the cores, at most 8.
  [[nodiscard]] int NumWorkers() const;
  [[nodiscard]] bool Check() const;
};

struct ClusterModels {
  size_t num_images = 0;
  std::vector<colmap::Reconstruction> models;  // may be empty: it failed
  double seconds = 0;
};

// Called from a mapping worker when cluster `index` is mapped (not when it
// was stopped).
using ClusterDoneCallback =
    std::function<void(int index, const ClusterModels& result)>;

// The order in which clusters are mapped: indices into `sizes`, the largest
// first (the longest job starts first), equal sizes in index order.
std::vector<int> LargestFirst(const std::vector<size_t>& sizes);

// Maps each cluster (a set of image names). `stop` is polled; a stopped
// mapper ends early and its cluster's result is incomplete (and not passed to
// `done`).
std::vector<ClusterModels> MapEachCluster(
    const ClusterMappingOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const std::string& image_path, const std::string& database_path,
    const std::vector<std::set<std::string>>& clusters,
    const StopCallback& stop, const ClusterDoneCallback& done = nullptr);

}  // namespace parallel_sfm
}  // namespace colmap_ext
