#include "parallel_sfm/partition.h"

#include <random>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace parallel_sfm {
namespace {

// `blocks` dense blocks of `size` vertices (random strong edges) joined in a
// chain by a few weak edges.
ViewGraph Blocks(int blocks, int size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> strong(0.6, 1.0), coin(0, 1);
  std::vector<ViewGraphEdge> edges;
  for (int b = 0; b < blocks; ++b) {
    for (int i = 0; i < size; ++i) {
      for (int j = i + 1; j < size; ++j) {
        if (coin(rng) < 0.5) edges.push_back({b * size + i, b * size + j, 0, 0, strong(rng)});
      }
      if (i + 1 < size) edges.push_back({b * size + i, b * size + i + 1, 0, 0, strong(rng)});
    }
    if (b + 1 < blocks) {
      for (int k = 0; k < 3; ++k) {
        edges.push_back({b * size + k, (b + 1) * size + size - 1 - k, 0, 0, 0.05});
      }
    }
  }
  return ViewGraph::FromWeightedEdges(blocks * size, edges);
}

std::vector<int> All(int n) {
  std::vector<int> v(n);
  for (int i = 0; i < n; ++i) v[i] = i;
  return v;
}

TEST(Partition, CutsTwoBlocksOnTheWeakEdges) {
  for (const int size : {20, 400}) {  // dense and sparse eigensolver paths
    const ViewGraph graph = Blocks(2, size, 1);
    const auto labels = Bipartition(graph, All(2 * size), PartitionMethod::kSpectral);
    for (int i = 1; i < size; ++i) {
      EXPECT_EQ(labels[i], labels[0]);
      EXPECT_EQ(labels[size + i], labels[size]);
    }
    EXPECT_NE(labels[0], labels[size]);
  }
}

TEST(Partition, NormalizedCutValueByHand) {
  // Square 0-1-2-3-0 with weights 1, 2, 1, 2, every degree 3. {0, 1} | {2, 3}
  // cuts 1-2 and 3-0 (4) with volumes 6 and 6: 4/6 + 4/6. {0, 3} | {1, 2}
  // cuts 0-1 and 2-3 (2): 2/6 + 2/6.
  const ViewGraph graph = ViewGraph::FromWeightedEdges(
      4, {{0, 1, 0, 0, 1}, {1, 2, 0, 0, 2}, {2, 3, 0, 0, 1}, {3, 0, 0, 0, 2}});
  EXPECT_DOUBLE_EQ(NormalizedCutValue(graph, All(4), {0, 0, 1, 1}), 4.0 / 3);
  EXPECT_DOUBLE_EQ(NormalizedCutValue(graph, All(4), {0, 1, 1, 0}), 2.0 / 3);
}

// The production path (ScenePartitioner, size-bounded recursive cuts):
// the clusters' normalized cut over the whole graph is no worse with our
// spectral cut than with COLMAP's METIS cut.
TEST(Partition, NotWorseThanColmapsMetisCut) {
  const auto ncut_of = [](const ViewGraph& graph, const int bound,
                          const PartitionMethod method) {
    PartitionOptions options;
    options.max_cluster_size = bound;
    options.image_overlap = 0;
    options.method = method;
    const std::vector<Cluster> clusters = ScenePartitioner(options).Partition(graph);
    std::vector<int> labels(graph.NumVertices(), -1);
    for (size_t k = 0; k < clusters.size(); ++k) {
      for (const int v : clusters[k].core_images) labels[v] = static_cast<int>(k);
    }
    return NormalizedCutValue(graph, All(graph.NumVertices()), labels);
  };
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const ViewGraph graph = Blocks(4, 30, seed);
    for (const int bound : {30, 60}) {
      const double ours = ncut_of(graph, bound, PartitionMethod::kSpectral);
      const double metis = ncut_of(graph, bound, PartitionMethod::kMetis);
      EXPECT_LE(ours, metis + 1e-9) << "seed " << seed << ", bound " << bound;
    }
  }
}

TEST(Partition, SizeBoundAndOverlap) {
  const ViewGraph graph = Blocks(4, 30, 4);
  PartitionOptions options;
  options.max_cluster_size = 35;
  options.image_overlap = 5;
  ScenePartitioner partitioner(options);
  const std::vector<Cluster> clusters = partitioner.Partition(graph);
  ASSERT_EQ(clusters.size(), 4u);
  std::set<int> covered;
  for (const Cluster& c : clusters) {
    EXPECT_LE(static_cast<int>(c.core_images.size()), 35);
    EXPECT_LE(c.images.size(), c.core_images.size() + 5);
    EXPECT_GT(c.images.size(), c.core_images.size());
    for (int v : c.core_images) EXPECT_TRUE(covered.insert(v).second);
    // Each core is one block.
    for (int v : c.core_images) EXPECT_EQ(v / 30, c.core_images.front() / 30);
  }
  EXPECT_EQ(covered.size(), 120u);
  EXPECT_EQ(partitioner.Summary().cuts.size(), 3u);
}

// A strip survey's graph: `n` images in a row, each linked to the next
// `reach` ones, weaker with distance; the links across the gap after image
// `weak_after` are 5x weaker.
ViewGraph Strip(int n, int reach, int weak_after) {
  std::vector<ViewGraphEdge> edges;
  for (int i = 0; i < n; ++i) {
    for (int d = 1; d <= reach && i + d < n; ++d) {
      const bool across = i <= weak_after && i + d > weak_after;
      edges.push_back({i, i + d, 0, 0, (across ? 0.2 : 1.0) / d});
    }
  }
  return ViewGraph::FromWeightedEdges(n, edges);
}

TEST(Partition, AsFewClustersAsTheBoundAllows) {
  // ceil(n / max_cluster_size) clusters, each within the bound, for both
  // methods. The weak gap at 30 % of the strip is the best free cut, but
  // cutting there leaves a side that must be split again (one more
  // cluster than needed).
  for (const PartitionMethod method : {PartitionMethod::kSpectral, PartitionMethod::kMetis}) {
    for (const auto& [n, bound] : {std::pair{100, 60}, {100, 25}, {250, 80}}) {
      PartitionOptions options;
      options.max_cluster_size = bound;
      options.image_overlap = 0;
      options.method = method;
      ScenePartitioner partitioner(options);
      const auto clusters = partitioner.Partition(Strip(n, 4, 3 * n / 10 - 1));
      EXPECT_EQ(static_cast<int>(clusters.size()), (n + bound - 1) / bound)
          << static_cast<int>(method) << " " << n << " / " << bound;
      size_t covered = 0;
      for (const Cluster& c : clusters) {
        EXPECT_LE(static_cast<int>(c.core_images.size()), bound)
            << static_cast<int>(method);
        covered += c.core_images.size();
      }
      EXPECT_EQ(covered, static_cast<size_t>(n));
    }
  }
}

TEST(Partition, KWayNormalizedCutByHand) {
  // Three triangles joined in a chain by one edge of weight 1 each.
  std::vector<ViewGraphEdge> edges;
  for (int t = 0; t < 3; ++t) {
    edges.push_back({3 * t, 3 * t + 1, 0, 0, 2});
    edges.push_back({3 * t + 1, 3 * t + 2, 0, 0, 2});
    edges.push_back({3 * t, 3 * t + 2, 0, 0, 2});
  }
  edges.push_back({2, 3, 0, 0, 1});
  edges.push_back({5, 6, 0, 0, 1});
  const ViewGraph graph = ViewGraph::FromWeightedEdges(9, edges);
  // Volumes 13, 14, 13; cuts 1, 2, 1.
  EXPECT_NEAR(NormalizedCutValue(graph, All(9), {0, 0, 0, 1, 1, 1, 2, 2, 2}),
              1.0 / 13 + 2.0 / 14 + 1.0 / 13, 1e-12);
  // Label 1 unused (an empty part, as METIS may leave): the other two count.
  EXPECT_NEAR(NormalizedCutValue(graph, All(9), {0, 0, 0, 2, 2, 2, 2, 2, 2}),
              1.0 / 13 + 1.0 / 27, 1e-12);
}

TEST(Partition, DisconnectedPartsAndSingletons) {
  const ViewGraph graph = ViewGraph::FromWeightedEdges(
      5, {{0, 1, 0, 0, 1}, {2, 3, 0, 0, 1}});
  PartitionOptions options;
  ScenePartitioner partitioner(options);
  const auto clusters = partitioner.Partition(graph);
  ASSERT_EQ(clusters.size(), 2u);  // vertex 4 has no pair
  EXPECT_NE(clusters[0].component, clusters[1].component);
}

TEST(Partition, ClusterSizeBoundForTheWorkers) {
  PartitionOptions options;  // 500 images, min_cluster_size 50, overlap 50
  EXPECT_EQ(ClusterSizeBound(options, 120), 500);  // one worker
  options.min_num_clusters = 2;
  EXPECT_EQ(ClusterSizeBound(options, 120), 60);
  EXPECT_EQ(ClusterSizeBound(options, 121), 61);
  EXPECT_EQ(ClusterSizeBound(options, 99), 500);   // two would be below 50
  EXPECT_EQ(ClusterSizeBound(options, 100), 50);
  EXPECT_EQ(ClusterSizeBound(options, 3000), 500); // the bound cuts anyway
  options.min_num_clusters = 8;
  EXPECT_EQ(ClusterSizeBound(options, 1000), 125);
  // The overlap keeps its share of a cluster.
  EXPECT_EQ(ClusterOverlap(options, 500), 50);
  EXPECT_EQ(ClusterOverlap(options, 60), 6);
  EXPECT_EQ(ClusterOverlap(options, 61), 7);  // rounded up
  options.image_overlap = 0;
  EXPECT_EQ(ClusterOverlap(options, 60), 0);
}

TEST(Partition, OneClusterPerWorkerBelowTheBound) {
  PartitionOptions options;
  options.min_num_clusters = 2;
  options.min_cluster_size = 20;
  options.image_overlap = 50;
  ScenePartitioner partitioner(options);
  // Each image linked to the next 8: 8 outside candidates per half.
  const auto clusters = partitioner.Partition(Strip(100, 8, 29));
  ASSERT_EQ(clusters.size(), 2u);
  for (const Cluster& c : clusters) {
    EXPECT_EQ(c.core_images.size(), 50u);
    EXPECT_EQ(c.images.size(), 55u);  // 50 * 50 / 500 overlap images
  }
  // Too small a part to cut for the workers: one cluster.
  options.min_cluster_size = 60;
  ScenePartitioner whole(options);
  EXPECT_EQ(whole.Partition(Strip(100, 8, 29)).size(), 1u);
}

TEST(PartitionOptions, Check) {
  PartitionOptions options;
  EXPECT_TRUE(options.Check());
  options.max_cluster_size = 1;
  EXPECT_FALSE(options.Check());
  options = PartitionOptions();
  options.min_num_clusters = 0;
  EXPECT_FALSE(options.Check());
  options = PartitionOptions();
  options.min_cluster_size = 1;
  EXPECT_FALSE(options.Check());
  options = PartitionOptions();
  options.image_overlap = -1;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
