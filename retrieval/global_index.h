// Nearest-neighbour index over global (VLAD) descriptors (paper Sec.
// III.C.2). The backend (faiss HNSW or exact search) stays in the .cc file.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

// kHnsw: graph index (paper); kExact: brute-force L2 search; kAuto: chosen
// by the caller for its data (PairRetriever: by survey size) -- Create()
// needs kHnsw or kExact.
enum class IndexType { kAuto, kHnsw, kExact };

struct GlobalIndexOptions {
  IndexType type = IndexType::kHnsw;
  // HNSW friend number M: maximum connections per vertex (paper: 32).
  int hnsw_m = 32;
  // HNSW candidate-list size while building the graph (faiss default 40).
  int hnsw_ef_construction = 40;
  // HNSW candidate-list size while searching; must be >= the neighbours asked.
  int hnsw_ef_search = 320;

  [[nodiscard]] bool Check() const;
};

// The neighbours of one query, nearest first: database row and Euclidean
// (not squared) distance.
struct Neighbor {
  int id = -1;
  float distance = 0;
};

// Called on the calling thread after each batch of queries with the number
// of queries searched so far; it may throw to abandon the search (Stopped).
using SearchProgress = std::function<void(int done)>;

class GlobalIndex {
 public:
  virtual ~GlobalIndex() = default;

  // Throws std::invalid_argument for invalid options or type kAuto.
  static std::unique_ptr<GlobalIndex> Create(const GlobalIndexOptions& options);

  // Indexes every row of `vectors` (row i gets id i).
  virtual void Build(const FloatMatrix& vectors) = 0;

  // For each indexed vector, its `num_neighbors` nearest other indexed
  // vectors (fewer when the index is smaller), excluding itself.
  virtual std::vector<std::vector<Neighbor>> SearchAll(
      int num_neighbors, const SearchProgress& progress = nullptr) const = 0;

  // For each row of `queries`, its `num_neighbors` nearest indexed vectors,
  // leaving out the id self_ids[row] (-1: none).
  virtual std::vector<std::vector<Neighbor>> Search(
      const FloatMatrix& queries, int num_neighbors,
      const std::vector<int>& self_ids,
      const SearchProgress& progress = nullptr) const = 0;
};

}  // namespace retrieval
}  // namespace colmap_ext
