#include "parallel_sfm/cluster_mapper.h"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <thread>

#include "base/reconstruction_manager.h"
#include "util/logging.h"
#include "util/threading.h"
#include "util/timer.h"

namespace colmap_ext {
namespace parallel_sfm {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

int ClusterMappingOptions::NumWorkers() const {
  constexpr int kMaxNumWorkers = 8;
  return num_workers > 0
             ? num_workers
             : std::min(colmap::GetEffectiveNumThreads(-1), kMaxNumWorkers);
}

bool ClusterMappingOptions::Check() const {
  CHECK_OPTION_GT(init_num_trials, 0);
  return true;
}

namespace {

ClusterModels MapOneCluster(const colmap::IncrementalMapperOptions& options,
                            const std::string& image_path,
                            const std::string& database_path,
                            const StopCallback& stop) {
  colmap::Timer timer;
  timer.Start();
  colmap::ReconstructionManager manager;
  colmap::IncrementalMapperController mapper(&options, image_path,
                                             database_path, &manager);
  mapper.Start();
  while (!mapper.IsFinished()) {
    if (stop && stop()) mapper.Stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  mapper.Wait();
  ClusterModels result;
  result.num_images = options.image_names.size();
  for (size_t i = 0; i < manager.Size(); ++i) {
    result.models.push_back(manager.Get(i));
  }
  result.seconds = timer.ElapsedSeconds();
  return result;
}

}  // namespace

colmap::IncrementalMapperOptions ScheduledMapperOptions(
    const ClusterBundleSchedule schedule,
    colmap::IncrementalMapperOptions options) {
  if (schedule == ClusterBundleSchedule::kLight) {
    constexpr double kGlobalGrowth = 3;
    options.ba_global_images_ratio =
        std::max(options.ba_global_images_ratio, kGlobalGrowth);
    options.ba_global_points_ratio =
        std::max(options.ba_global_points_ratio, kGlobalGrowth);
    options.ba_local_max_refinements =
        std::min(options.ba_local_max_refinements, 1);
    constexpr double kLocalFunctionTolerance = 1e-3;
    options.ba_local_function_tolerance =
        std::max(options.ba_local_function_tolerance, kLocalFunctionTolerance);
    options.ba_global_max_refinements =
        std::min(options.ba_global_max_refinements, 1);
  }
  return options;
}

std::vector<int> LargestFirst(const std::vector<size_t>& sizes) {
  std::vector<int> order(sizes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](const int a, const int b) { return sizes[a] > sizes[b]; });
  return order;
}

std::vector<ClusterModels> MapEachCluster(
    const ClusterMappingOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const std::string& image_path, const std::string& database_path,
    const std::vector<std::set<std::string>>& clusters,
    const StopCallback& stop, const ClusterDoneCallback& done) {
  CHECK(options.Check());
  const int num_clusters = static_cast<int>(clusters.size());
  const int num_threads = colmap::GetEffectiveNumThreads(-1);
  // A given num_workers is kept; the default never exceeds the clusters.
  const int num_workers =
      options.num_workers > 0
          ? options.num_workers
          : std::max(1, std::min(num_clusters, options.NumWorkers()));
  const int threads_per_worker = std::max(1, num_threads / num_workers);

  std::vector<size_t> sizes;
  for (const auto& cluster : clusters) sizes.push_back(cluster.size());
  const std::vector<int> order = LargestFirst(sizes);

  std::vector<ClusterModels> results(num_clusters);
  colmap::ThreadPool pool(num_workers);
  for (const int c : order) {
    colmap::IncrementalMapperOptions cluster_options =
        ScheduledMapperOptions(options.ba_schedule, mapper_options);
    cluster_options.image_names.clear();
    cluster_options.image_names.insert(clusters[c].begin(), clusters[c].end());
    cluster_options.init_num_trials = options.init_num_trials;
    // As hierarchical_mapper: few models per cluster, little overlap.
    cluster_options.max_model_overlap = 3;
    if (cluster_options.num_threads < 0) {
      cluster_options.num_threads = threads_per_worker;
    }
    pool.AddTask([&, c, cluster_options]() {
      results[c] = MapOneCluster(cluster_options, image_path, database_path, stop);
      if (done && !(stop && stop())) done(c, results[c]);
    });
  }
  pool.Wait();
  return results;
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
