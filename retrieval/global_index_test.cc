#include "retrieval/global_index.h"

#include <algorithm>
#include <random>
#include <set>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

FloatMatrix RandomUnitVectors(int n, int dim, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  FloatMatrix m(n, dim);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < dim; ++j) m(i, j) = normal(rng);
    m.row(i).normalize();
  }
  return m;
}

// Reference: brute force in plain Eigen.
std::vector<int> BruteForce(const FloatMatrix& m, int q, int k) {
  std::vector<std::pair<float, int>> d;
  for (int i = 0; i < m.rows(); ++i) {
    if (i != q) d.emplace_back((m.row(i) - m.row(q)).squaredNorm(), i);
  }
  std::sort(d.begin(), d.end());
  std::vector<int> ids;
  for (int i = 0; i < k; ++i) ids.push_back(d[i].second);
  return ids;
}

double RecallAt(const GlobalIndexOptions& options, const FloatMatrix& m,
                int k) {
  auto index = GlobalIndex::Create(options);
  index->Build(m);
  const auto result = index->SearchAll(k);
  int hits = 0;
  for (int q = 0; q < m.rows(); ++q) {
    const std::vector<int> truth = BruteForce(m, q, k);
    const std::set<int> truth_set(truth.begin(), truth.end());
    EXPECT_EQ(result[q].size(), static_cast<size_t>(k));
    for (const Neighbor& n : result[q]) {
      EXPECT_NE(n.id, q);
      hits += truth_set.count(n.id);
    }
  }
  return static_cast<double>(hits) / (m.rows() * k);
}

TEST(GlobalIndex, HnswRecallAt10AgainstBruteForce) {
  const FloatMatrix m = RandomUnitVectors(2000, 64, 1);
  GlobalIndexOptions options;
  options.type = IndexType::kHnsw;
  EXPECT_GE(RecallAt(options, m, 10), 0.95);
}

TEST(GlobalIndex, ExactSearchIsExact) {
  const FloatMatrix m = RandomUnitVectors(300, 32, 2);
  GlobalIndexOptions options;
  options.type = IndexType::kExact;
  EXPECT_DOUBLE_EQ(RecallAt(options, m, 10), 1.0);
}

TEST(GlobalIndex, DistancesAreEuclideanAndSorted) {
  const FloatMatrix m = RandomUnitVectors(50, 8, 3);
  for (const IndexType type : {IndexType::kExact, IndexType::kHnsw}) {
    GlobalIndexOptions options;
    options.type = type;
    auto index = GlobalIndex::Create(options);
    index->Build(m);
    const auto result = index->SearchAll(5);
    for (int q = 0; q < m.rows(); ++q) {
      for (size_t j = 0; j < result[q].size(); ++j) {
        const Neighbor& n = result[q][j];
        EXPECT_NEAR(n.distance, (m.row(n.id) - m.row(q)).norm(), 1e-4);
        if (j > 0) {
          EXPECT_GE(n.distance, result[q][j - 1].distance);
        }
      }
    }
  }
}

TEST(GlobalIndex, SearchWithExternalQueries) {
  const FloatMatrix m = RandomUnitVectors(200, 16, 5);
  const FloatMatrix queries = RandomUnitVectors(10, 16, 6);
  GlobalIndexOptions options;
  options.type = IndexType::kExact;
  auto index = GlobalIndex::Create(options);
  index->Build(m);
  std::vector<int> self_ids(10, -1);
  self_ids[3] = 7;
  const auto result = index->Search(queries, 5, self_ids);
  ASSERT_EQ(result.size(), 10u);
  for (int q = 0; q < 10; ++q) {
    std::vector<std::pair<float, int>> d;
    for (int i = 0; i < m.rows(); ++i) {
      if (i != self_ids[q]) d.emplace_back((m.row(i) - queries.row(q)).squaredNorm(), i);
    }
    std::sort(d.begin(), d.end());
    ASSERT_EQ(result[q].size(), 5u);
    for (int j = 0; j < 5; ++j) EXPECT_EQ(result[q][j].id, d[j].second);
  }
}

TEST(GlobalIndex, FewerVectorsThanNeighbors) {
  const FloatMatrix m = RandomUnitVectors(4, 8, 4);
  GlobalIndexOptions options;
  auto index = GlobalIndex::Create(options);
  index->Build(m);
  const auto result = index->SearchAll(300);
  ASSERT_EQ(result.size(), 4u);
  for (const auto& r : result) EXPECT_EQ(r.size(), 3u);
}

TEST(GlobalIndexOptions, Check) {
  GlobalIndexOptions options;
  EXPECT_TRUE(options.Check());
  // kAuto is the caller's to resolve: no silent default.
  options.type = IndexType::kAuto;
  EXPECT_THROW(GlobalIndex::Create(options), std::invalid_argument);
  options = GlobalIndexOptions();
  options.hnsw_m = 1;
  EXPECT_FALSE(options.Check());
  options = GlobalIndexOptions();
  options.hnsw_ef_search = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
