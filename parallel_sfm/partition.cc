#include "parallel_sfm/partition.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymEigsSolver.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <unordered_map>

#include "base/graph_cut.h"
#include "util/logging.h"

namespace colmap_ext {
namespace parallel_sfm {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool PartitionOptions::Check() const {
  CHECK_OPTION_GE(max_cluster_size, 2);
  CHECK_OPTION_GE(min_num_clusters, 1);
  CHECK_OPTION_GE(min_cluster_size, 2);
  CHECK_OPTION_GE(image_overlap, 0);
  return true;
}

int ClusterSizeBound(const PartitionOptions& options, const int part_size) {
  const int clusters =
      std::min(options.min_num_clusters, part_size / options.min_cluster_size);
  if (clusters <= 1) return options.max_cluster_size;
  return std::min(options.max_cluster_size,
                  (part_size + clusters - 1) / clusters);
}

int ClusterOverlap(const PartitionOptions& options, const int size_bound) {
  if (size_bound >= options.max_cluster_size) return options.image_overlap;
  const int64_t scaled = static_cast<int64_t>(options.image_overlap) * size_bound;
  return static_cast<int>((scaled + options.max_cluster_size - 1) /
                          options.max_cluster_size);
}

namespace {

// Below this size the dense eigensolver is used.
constexpr int kMaxDenseSize = 300;

// Position of each graph vertex in `vertices`, -1 outside.
std::vector<int> LocalIndex(const ViewGraph& graph,
                            const std::vector<int>& vertices) {
  std::vector<int> local(graph.NumVertices(), -1);
  for (size_t i = 0; i < vertices.size(); ++i) local[vertices[i]] = static_cast<int>(i);
  return local;
}

// The sub-graph on `vertices` as a spectral cut sees it: each graph
// vertex's position in `vertices` (-1 outside) and the local degrees (edges
// inside `vertices` only).
struct LocalSubgraph {
  LocalSubgraph(const ViewGraph& graph, const std::vector<int>& vertices)
      : vertices(vertices),
        local(LocalIndex(graph, vertices)),
        degrees(vertices.size(), 0) {
    for (size_t i = 0; i < vertices.size(); ++i) {
      for (const auto& [v, w] : graph.Neighbors(vertices[i])) {
        if (local[v] >= 0) degrees[i] += w;
      }
    }
  }
  const std::vector<int>& vertices;
  const std::vector<int> local;
  std::vector<double> degrees;
};

// Second eigenvector of D^-1/2 W D^-1/2 (the Fiedler vector of the
// normalized Laplacian), mapped back by D^-1/2.
Eigen::VectorXd FiedlerVector(const ViewGraph& graph, const LocalSubgraph& sub) {
  const std::vector<int>& vertices = sub.vertices;
  const std::vector<int>& local = sub.local;
  const std::vector<double>& degrees = sub.degrees;
  const int n = static_cast<int>(vertices.size());
  std::vector<Eigen::Triplet<double>> triplets;
  for (int i = 0; i < n; ++i) {
    for (const auto& [v, w] : graph.Neighbors(vertices[i])) {
      const int j = local[v];
      if (j >= 0) {
        triplets.emplace_back(i, j, w / std::sqrt(degrees[i] * degrees[j]));
      }
    }
  }
  Eigen::SparseMatrix<double> m(n, n);
  m.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::VectorXd fiedler;
  if (n <= kMaxDenseSize) {
    const Eigen::MatrixXd dense(m);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(dense);
    fiedler = solver.eigenvectors().col(n - 2);  // ascending eigenvalues
  } else {
    Spectra::SparseSymMatProd<double> op(m);
    Spectra::SymEigsSolver<Spectra::SparseSymMatProd<double>> eigs(
        op, 2, std::min(n, 40));
    eigs.init();
    eigs.compute(Spectra::SortRule::LargestAlge, 2000, 1e-8);
    if (eigs.info() != Spectra::CompInfo::Successful) {
      throw std::runtime_error("the sparse eigensolver did not converge");
    }
    fiedler = eigs.eigenvectors().col(1);  // descending eigenvalues
  }
  for (int i = 0; i < n; ++i) fiedler(i) /= std::sqrt(degrees[i]);
  return fiedler;
}

// The prefix of `order` (split point) with the smallest normalized cut
// among the prefix sizes `allowed` accepts.
std::vector<int> BestSweepCut(const ViewGraph& graph, const LocalSubgraph& sub,
                              const std::vector<int>& order,
                              const std::function<bool(int)>& allowed) {
  const std::vector<int>& vertices = sub.vertices;
  const std::vector<int>& local = sub.local;
  const std::vector<double>& degrees = sub.degrees;
  const int n = static_cast<int>(vertices.size());
  const double total = std::accumulate(degrees.begin(), degrees.end(), 0.0);
  std::vector<char> in_a(n, 0);
  double cut = 0, vol_a = 0, best = std::numeric_limits<double>::infinity();
  int best_size = -1;
  for (int k = 0; k + 1 < n; ++k) {
    const int i = order[k];
    double to_a = 0;
    for (const auto& [v, w] : graph.Neighbors(vertices[i])) {
      if (local[v] >= 0 && in_a[local[v]]) to_a += w;
    }
    in_a[i] = 1;
    cut += degrees[i] - 2 * to_a;
    vol_a += degrees[i];
    const double vol_b = total - vol_a;
    if (vol_a <= 0 || vol_b <= 0 || !allowed(k + 1)) continue;
    const double ncut = cut / vol_a + cut / vol_b;
    if (ncut < best) {
      best = ncut;
      best_size = k + 1;
    }
  }
  if (best_size < 0) {
    // No allowed prefix with volume on both sides: the first allowed one.
    best_size = 1;
    while (best_size + 1 < n && !allowed(best_size)) ++best_size;
  }
  std::vector<int> labels(n, 1);
  for (int k = 0; k < best_size; ++k) labels[order[k]] = 0;
  return labels;
}

std::vector<int> SpectralBipartition(const ViewGraph& graph,
                                     const std::vector<int>& vertices,
                                     const std::function<bool(int)>& allowed) {
  const LocalSubgraph sub(graph, vertices);
  const Eigen::VectorXd fiedler = FiedlerVector(graph, sub);
  std::vector<int> order(vertices.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return fiedler(a) < fiedler(b); });
  return BestSweepCut(graph, sub, order, allowed);
}

int NumClustersNeeded(const int size, const int max_cluster_size) {
  return (size + max_cluster_size - 1) / max_cluster_size;
}

// COLMAP's METIS normalized cut of `vertices` into `num_parts` parts.
std::vector<int> MetisPartition(const ViewGraph& graph,
                                const std::vector<int>& vertices,
                                const int num_parts) {
  const std::vector<int> local = LocalIndex(graph, vertices);
  std::vector<std::pair<int, int>> edges;
  std::vector<int> weights;
  for (const ViewGraphEdge& e : graph.Edges()) {
    if (local[e.image1] >= 0 && local[e.image2] >= 0) {
      edges.emplace_back(local[e.image1], local[e.image2]);
      // METIS takes integer weights.
      weights.push_back(std::max(1, static_cast<int>(std::lround(1000 * e.weight))));
    }
  }
  const auto labels_map =
      colmap::ComputeNormalizedMinGraphCut(edges, weights, num_parts);
  std::vector<int> labels(vertices.size(), 0);
  for (const auto& [v, label] : labels_map) labels[v] = label;
  return labels;
}

}  // namespace

double NormalizedCutValue(const ViewGraph& graph,
                          const std::vector<int>& vertices,
                          const std::vector<int>& labels) {
  const std::vector<int> local = LocalIndex(graph, vertices);
  const int num_parts = *std::max_element(labels.begin(), labels.end()) + 1;
  std::vector<double> cut(num_parts, 0), vol(num_parts, 0);
  for (size_t i = 0; i < vertices.size(); ++i) {
    for (const auto& [v, w] : graph.Neighbors(vertices[i])) {
      if (local[v] < 0) continue;
      vol[labels[i]] += w;
      if (labels[local[v]] != labels[i]) cut[labels[i]] += w;
    }
  }
  double ncut = 0;
  for (int k = 0; k < num_parts; ++k) {
    // An empty part (METIS may leave one) or an isolated one adds nothing.
    if (vol[k] > 0) ncut += cut[k] / vol[k];
  }
  return ncut;
}

std::vector<int> Bipartition(const ViewGraph& graph,
                             const std::vector<int>& vertices,
                             const PartitionMethod method) {
  CHECK_GE(vertices.size(), 2);
  return method == PartitionMethod::kMetis
             ? MetisPartition(graph, vertices, 2)
             : SpectralBipartition(graph, vertices, [](int) { return true; });
}

ScenePartitioner::ScenePartitioner(const PartitionOptions& options)
    : options_(options) {
  CHECK(options_.Check());
}

std::vector<Cluster> ScenePartitioner::Partition(const ViewGraph& graph) {
  std::vector<Cluster> clusters;
  const auto components = graph.ConnectedComponents();
  for (size_t c = 0; c < components.size(); ++c) {
    if (components[c].size() < 2) continue;
    std::vector<std::vector<int>> leaves;
    const int bound =
        ClusterSizeBound(options_, static_cast<int>(components[c].size()));
    Split(graph, components[c], bound, &leaves);
    for (auto& leaf : leaves) {
      Cluster cluster;
      cluster.core_images = std::move(leaf);
      cluster.component = static_cast<int>(c);
      ExpandWithOverlap(graph, ClusterOverlap(options_, bound), &cluster);
      clusters.push_back(std::move(cluster));
    }
  }
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const Cluster& a, const Cluster& b) {
                     return a.images.size() > b.images.size();
                   });
  return clusters;
}

void ScenePartitioner::Split(const ViewGraph& graph, std::vector<int> vertices,
                             const int max_size,
                             std::vector<std::vector<int>>* leaves) {
  const int n = static_cast<int>(vertices.size());
  if (n <= max_size) {
    leaves->push_back(std::move(vertices));
    return;
  }
  // As few clusters as the size bound allows: a split is only taken if its
  // two sides together need no more clusters than the whole (without this
  // the best cut of 1,000 images at a bound of 250 made 7 clusters).
  const int needed = NumClustersNeeded(n, max_size);
  std::vector<int> labels;
  int num_parts = 2;
  if (options_.method == PartitionMethod::kMetis) {
    num_parts = needed;
    labels = MetisPartition(graph, vertices, num_parts);
  } else {
    labels = SpectralBipartition(graph, vertices, [&](int size_a) {
      return NumClustersNeeded(size_a, max_size) +
                 NumClustersNeeded(n - size_a, max_size) <=
             needed;
    });
  }
  std::vector<std::vector<int>> sides(num_parts);
  for (int i = 0; i < n; ++i) sides[labels[i]].push_back(vertices[i]);
  PartitionSummary::Cut cut;
  for (const auto& side : sides) cut.sizes.push_back(static_cast<int>(side.size()));
  cut.ncut = NormalizedCutValue(graph, vertices, labels);
  summary_.cuts.push_back(std::move(cut));
  const int non_empty = static_cast<int>(std::count_if(
      sides.begin(), sides.end(), [](const auto& s) { return !s.empty(); }));
  if (non_empty < 2) {
    // No cut found (cannot happen for a connected graph with >= 2
    // vertices); keep the cluster rather than loop.
    leaves->push_back(std::move(vertices));
    return;
  }
  for (auto& side : sides) {
    for (auto& part : graph.ComponentsWithin(side)) {
      Split(graph, std::move(part), max_size, leaves);
    }
  }
}

void ScenePartitioner::ExpandWithOverlap(const ViewGraph& graph,
                                         const int overlap,
                                         Cluster* cluster) const {
  std::vector<char> inside(graph.NumVertices(), 0);
  for (const int v : cluster->core_images) inside[v] = 1;
  std::unordered_map<int, double> strength;
  for (const int v : cluster->core_images) {
    for (const auto& [u, w] : graph.Neighbors(v)) {
      if (!inside[u]) strength[u] += w;
    }
  }
  std::vector<std::pair<double, int>> candidates;
  for (const auto& [u, s] : strength) candidates.emplace_back(-s, u);
  std::sort(candidates.begin(), candidates.end());
  cluster->images = cluster->core_images;
  for (size_t i = 0; i < candidates.size() &&
                     static_cast<int>(i) < overlap;
       ++i) {
    cluster->images.push_back(candidates[i].second);
  }
  std::sort(cluster->images.begin(), cluster->images.end());
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
