// Scene partition (paper Sec. III.E): recursive normalized-cut bipartition
// (Shi & Malik 2000) of the view graph into as few clusters of bounded size
// as the bound allows (each cut: the best Ncut among the balanced enough
// split points; METIS: a k-way cut), then
// expansion of each cluster by its most strongly connected outside images so
// that neighbouring clusters share images to merge on.
#pragma once

#include <string>
#include <vector>

#include "parallel_sfm/view_graph.h"

namespace colmap_ext {
namespace parallel_sfm {

// kSpectral: Fiedler vector of the normalized Laplacian (Spectra) and the
// best normalized-cut sweep over it; kMetis: COLMAP's METIS normalized cut.
enum class PartitionMethod { kSpectral, kMetis };

struct PartitionOptions {
  // Clusters are split until they have at most this many images (before the
  // overlap expansion), into as few as the bound allows: a connected part of
  // N images gives ceil(N / max_cluster_size) clusters, >= 2 (paper's
  // tool: 500).
  int max_cluster_size = 500;
  // A connected part is also cut into min_num_clusters clusters (the workers
  // that map them at once; the caller's, >= 1) as long as each keeps at
  // least min_cluster_size images (>= 2): a part below max_cluster_size
  // would otherwise be one cluster on one worker.
  int min_num_clusters = 1;
  int min_cluster_size = 50;
  // Outside images added to each cluster, the most strongly connected first
  // (the authors' tool: 50), >= 0; where min_num_clusters lowers the size
  // bound, the overlap is lowered in proportion (the same share of a
  // cluster).
  int image_overlap = 50;
  PartitionMethod method = PartitionMethod::kSpectral;

  [[nodiscard]] bool Check() const;
};

// Ncut = sum over parts A of cut(A, V - A) / assoc(A, V) of the split of
// `vertices` (labels[i] in {0, ..., k-1} for vertices[i]), counting only
// edges inside `vertices`; for two parts cut(A, B) / assoc(A, V) +
// cut(A, B) / assoc(B, V). A part without volume (empty or without edges)
// adds nothing.
double NormalizedCutValue(const ViewGraph& graph,
                          const std::vector<int>& vertices,
                          const std::vector<int>& labels);

// Two-way split of the connected vertex set `vertices` with the smallest
// normalized cut found by `method`; returns a label (0/1) per vertex.
std::vector<int> Bipartition(const ViewGraph& graph,
                             const std::vector<int>& vertices,
                             PartitionMethod method);

struct Cluster {
  std::vector<int> core_images;   // from the partition, disjoint
  std::vector<int> images;        // core + overlap images, sorted
  int component = 0;              // connected part of the view graph
};

struct PartitionSummary {
  struct Cut {
    std::vector<int> sizes;  // of the parts
    double ncut = 0;
  };
  std::vector<Cut> cuts;  // every split made, in order
};

class ScenePartitioner {
 public:
  explicit ScenePartitioner(const PartitionOptions& options);

  // Clusters of every connected component (singletons are dropped: an image
  // without verified pairs cannot be reconstructed), largest first.
  std::vector<Cluster> Partition(const ViewGraph& graph);

  const PartitionSummary& Summary() const { return summary_; }

 private:
  void Split(const ViewGraph& graph, std::vector<int> vertices, int max_size,
             std::vector<std::vector<int>>* leaves);
  void ExpandWithOverlap(const ViewGraph& graph, int overlap,
                         Cluster* cluster) const;

  PartitionOptions options_;
  PartitionSummary summary_;
};

// The size bound that cuts a connected part of `part_size` images: the
// options' max_cluster_size, or smaller so that the part gives
// min_num_clusters clusters (fewer where they would have fewer than
// min_cluster_size images).
int ClusterSizeBound(const PartitionOptions& options, int part_size);

// The overlap of the clusters of a part cut at `size_bound`: image_overlap
// at max_cluster_size, in proportion below it (rounded up).
int ClusterOverlap(const PartitionOptions& options, int size_bound);



}  // namespace parallel_sfm
}  // namespace colmap_ext
