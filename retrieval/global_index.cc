#include "retrieval/global_index.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>

#include "util/logging.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool GlobalIndexOptions::Check() const {
  CHECK_OPTION_GE(hnsw_m, 2);
  CHECK_OPTION_GT(hnsw_ef_construction, 0);
  CHECK_OPTION_GT(hnsw_ef_search, 0);
  return true;
}

namespace {

class FaissGlobalIndex : public GlobalIndex {
 public:
  explicit FaissGlobalIndex(const GlobalIndexOptions& options)
      : options_(options) {}

  void Build(const FloatMatrix& vectors) override {
    num_vectors_ = static_cast<int>(vectors.rows());
    dim_ = static_cast<int>(vectors.cols());
    index_ = MakeIndex(dim_);
    // faiss inserts HNSW nodes in parallel, and the graph it builds then
    // depends on thread timing; one thread makes retrieval reproducible, so
    // that a rerun after an interruption retrieves (and skips) the same pairs.
    const int num_threads = omp_get_max_threads();
    omp_set_num_threads(1);
    index_->add(vectors.rows(), vectors.data());
    omp_set_num_threads(num_threads);
  }

  std::vector<std::vector<Neighbor>> SearchAll(
      const int num_neighbors,
      const SearchProgress& progress) const override {
    // Queries are the indexed vectors, read back from the index in batches so
    // that no second copy of all vectors is held.
    std::vector<std::vector<Neighbor>> result(num_vectors_);
    std::vector<float> queries(static_cast<size_t>(kBatchSize) * dim_);
    for (int first = 0; first < num_vectors_; first += kBatchSize) {
      const int n = std::min(kBatchSize, num_vectors_ - first);
      index_->reconstruct_n(first, n, queries.data());
      std::vector<int> self_ids(n);
      for (int b = 0; b < n; ++b) self_ids[b] = first + b;
      SearchRows(queries.data(), n, num_neighbors, self_ids.data(),
                 &result[first]);
      if (progress) progress(first + n);
    }
    return result;
  }

  std::vector<std::vector<Neighbor>> Search(
      const FloatMatrix& queries, const int num_neighbors,
      const std::vector<int>& self_ids,
      const SearchProgress& progress) const override {
    CHECK_EQ(queries.cols(), dim_);
    CHECK_EQ(static_cast<size_t>(queries.rows()), self_ids.size());
    const int num_queries = static_cast<int>(queries.rows());
    std::vector<std::vector<Neighbor>> result(num_queries);
    for (int first = 0; first < num_queries; first += kBatchSize) {
      const int n = std::min(kBatchSize, num_queries - first);
      SearchRows(queries.data() + static_cast<size_t>(first) * dim_, n,
                 num_neighbors, &self_ids[first], &result[first]);
      if (progress) progress(first + n);
    }
    return result;
  }

 private:
  static constexpr int kBatchSize = 1024;

  // Searches n query rows; the id self_ids[b] is left out of row b's result.
  void SearchRows(const float* queries, const int n, const int num_neighbors,
                  const int* self_ids,
                  std::vector<Neighbor>* results) const {
    const int k = std::min(num_neighbors, num_vectors_ - 1);
    if (k <= 0) {
      return;
    }
    // One more than asked, since a query may find itself.
    const int k_search = k + 1;
    if (auto* hnsw = dynamic_cast<faiss::IndexHNSW*>(index_.get())) {
      hnsw->hnsw.efSearch = std::max(options_.hnsw_ef_search, k_search);
    }
    std::vector<float> distances(static_cast<size_t>(n) * k_search);
    std::vector<faiss::Index::idx_t> labels(distances.size());
    index_->search(n, queries, k_search, distances.data(), labels.data());
    for (int b = 0; b < n; ++b) {
      results[b] = CollectNeighbors(self_ids[b], k, k_search,
                                    &distances[size_t(b) * k_search],
                                    &labels[size_t(b) * k_search]);
    }
  }

  static std::vector<Neighbor> CollectNeighbors(const int query, const int k,
                                                const int k_search,
                                                const float* distances,
                                                const faiss::Index::idx_t* labels) {
    std::vector<Neighbor> neighbors;
    neighbors.reserve(k);
    for (int j = 0; j < k_search && static_cast<int>(neighbors.size()) < k;
         ++j) {
      if (labels[j] < 0 || labels[j] == query) {
        continue;
      }
      neighbors.push_back({static_cast<int>(labels[j]),
                           std::sqrt(std::max(distances[j], 0.f))});
    }
    return neighbors;
  }

  std::unique_ptr<faiss::Index> MakeIndex(const int dim) const {
    if (options_.type == IndexType::kExact) {
      return std::make_unique<faiss::IndexFlatL2>(dim);
    }
    auto hnsw = std::make_unique<faiss::IndexHNSWFlat>(dim, options_.hnsw_m);
    hnsw->hnsw.efConstruction = options_.hnsw_ef_construction;
    hnsw->hnsw.efSearch = options_.hnsw_ef_search;
    return hnsw;
  }

  GlobalIndexOptions options_;
  std::unique_ptr<faiss::Index> index_;
  int num_vectors_ = 0;
  int dim_ = 0;
};

}  // namespace

std::unique_ptr<GlobalIndex> GlobalIndex::Create(
    const GlobalIndexOptions& options) {
  if (!options.Check()) {
    throw std::invalid_argument("invalid global index options");
  }
  if (options.type == IndexType::kAuto) {
    throw std::invalid_argument("index type auto must be resolved first");
  }
  return std::make_unique<FaissGlobalIndex>(options);
}

}  // namespace retrieval
}  // namespace colmap_ext
