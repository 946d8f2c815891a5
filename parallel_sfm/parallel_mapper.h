// Divide-and-conquer SfM over the weighted view graph (paper Sec. III.E):
// partition -> map clusters in parallel -> merge -> final global BA. Run()
// only strings the named stages together.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "base/reconstruction.h"
#include "common/stop.h"
#include "controllers/incremental_mapper.h"
#include "parallel_sfm/cluster_mapper.h"
#include "parallel_sfm/georeference.h"
#include "parallel_sfm/global_refinement.h"
#include "parallel_sfm/model_merger.h"
#include "parallel_sfm/partition.h"
#include "parallel_sfm/stage_store.h"
#include "parallel_sfm/view_graph.h"

namespace colmap_ext {
namespace parallel_sfm {

struct ParallelMapperOptions {
  ViewGraphOptions view_graph;
  PartitionOptions partition;
  ClusterMappingOptions mapping;
  MergeOptions merge;
  GlobalRefinementOptions refinement;
  GeoreferenceOptions georeference;

  [[nodiscard]] bool Check() const;
};

struct ParallelMapperReport {
  struct ClusterStats {
    size_t num_images = 0, num_registered = 0, num_points = 0, num_models = 0;
    double mean_reprojection_error = 0;  // px, over its models' observations
    double seconds = 0;
    // The cluster's images from the partition and those added as overlap
    // (empty when not known, as for a single cluster-stage job).
    std::vector<std::string> core_images, overlap_images;
  };
  std::vector<ClusterStats> clusters;
  bool partition_reused = false;            // read from the stage store
  std::vector<int> clusters_reused;         // indices read from the store
  PartitionSummary partition;
  std::vector<MergeLogEntry> merges;
  std::vector<RefinementSummary> refinements;  // one per final model
  // With position priors (SetPositionPriors): each final model's fit to
  // them, in order; empty without.
  std::vector<PriorFit> prior_fits;
  std::vector<std::string> images_left_out;    // in no final model
  double partition_seconds = 0, mapping_seconds = 0, merge_seconds = 0,
         refinement_seconds = 0;
};

class ParallelMapper {
 public:
  // `image_names[v]` names vertex v of the graph given to Run(). With a
  // `store`, finished stages of an earlier run are reused and new ones kept.
  ParallelMapper(const ParallelMapperOptions& options,
                 const colmap::IncrementalMapperOptions& mapper_options,
                 std::string image_path, std::string database_path,
                 std::vector<std::string> image_names,
                 StopCallback stop = nullptr,
                 StageStore* store = nullptr);

  // The images' position priors by name, in a local metric frame (x east,
  // y north, z up; georeference.h): the merge and the refinement put the
  // models into it. None (the default): the models keep COLMAP's frame.
  void SetPositionPriors(
      std::unordered_map<std::string, Eigen::Vector3d> positions);

  // Models of the survey, largest first. Throws Stopped when stopped.
  std::vector<colmap::Reconstruction> Run(const ViewGraph& graph);

  // One stage at a time on the store (a batch scheduler's jobs sharing a
  // workspace; Run() afterwards merges what the stages stored):
  // the partition only, stored; returns the number of clusters.
  size_t RunPartitionStage(const ViewGraph& graph);
  // Cluster `index` of the stored partition, stored when mapped (nothing
  // when an earlier job stored it, `reused`). Throws std::runtime_error
  // without a stored partition or for an index beyond it, Stopped when
  // stopped.
  struct ClusterStageResult {
    bool reused = false;
    ParallelMapperReport::ClusterStats stats;
  };
  ClusterStageResult RunClusterStage(int index);

  // The partition of an earlier run (stored), or a new one (then stored):
  // what the cluster jobs of a distributed run map.
  std::vector<Cluster> PartitionScene(const ViewGraph& graph);

  const ParallelMapperReport& Report() const { return report_; }

 private:
  // The stages of Run() after the partition, each taking the one before's
  // result.
  std::vector<colmap::Reconstruction> MapClusters(
      const std::vector<Cluster>& clusters);
  std::vector<colmap::Reconstruction> MergeModels(
      std::vector<colmap::Reconstruction> models);
  void RefineModels(std::vector<colmap::Reconstruction>* models);
  // With priors: each model aligned to them, refined with them, measured.
  void RefineGeoreferenced(const colmap::DatabaseCache& cache,
                           colmap::Reconstruction* model);

  void CheckStop() const;
  // kOneCluster when no merge succeeded: every model is one cluster's.
  ModelSource Source() const;
  std::vector<ClusterModels> MapOrReuseClusters(
      const std::vector<Cluster>& clusters);
  void ListImagesLeftOut(const std::vector<colmap::Reconstruction>& models);

  ParallelMapperOptions options_;
  colmap::IncrementalMapperOptions mapper_options_;
  std::string image_path_;
  std::string database_path_;
  std::vector<std::string> image_names_;
  StopCallback stop_;
  StageStore* store_;
  PositionPriors priors_;
  ParallelMapperReport report_;
};

}  // namespace parallel_sfm
}  // namespace colmap_ext
