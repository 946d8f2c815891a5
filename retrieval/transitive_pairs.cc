#include "retrieval/transitive_pairs.h"

#include <algorithm>
#include <map>
#include <set>
#include <tuple>
#include <unordered_map>

#include "util/logging.h"

namespace colmap_ext {
namespace retrieval {
namespace {

struct Support {
  int num_common = 0;  // common verified neighbours
  long strength = 0;   // sum of the weaker of the two inlier counts
};

using Pair = std::pair<uint32_t, uint32_t>;

Pair Ordered(uint32_t a, uint32_t b) { return a < b ? Pair(a, b) : Pair(b, a); }

// Support of every closing pair not verified, over all triangles.
std::map<Pair, Support> CountSupport(const std::vector<VerifiedPair>& verified) {
  std::unordered_map<uint32_t, std::vector<std::pair<uint32_t, int>>> adjacency;
  std::set<Pair> is_verified;
  for (const auto& p : verified) {
    if (p.image_id1 == p.image_id2) continue;
    if (!is_verified.insert(Ordered(p.image_id1, p.image_id2)).second) continue;
    adjacency[p.image_id1].emplace_back(p.image_id2, p.num_inliers);
    adjacency[p.image_id2].emplace_back(p.image_id1, p.num_inliers);
  }
  std::map<Pair, Support> support;
  for (const auto& [b, neighbours] : adjacency) {
    for (size_t i = 0; i < neighbours.size(); ++i) {
      for (size_t j = i + 1; j < neighbours.size(); ++j) {
        const Pair pair = Ordered(neighbours[i].first, neighbours[j].first);
        if (is_verified.count(pair)) continue;
        Support& s = support[pair];
        ++s.num_common;
        s.strength += std::min(neighbours[i].second, neighbours[j].second);
      }
    }
  }
  return support;
}

}  // namespace

ImageIdPairs TransitivePairs(const std::vector<VerifiedPair>& verified,
                             const int max_pairs_per_image,
                             const std::function<bool(uint32_t, uint32_t)>& tried) {
  CHECK_GT(max_pairs_per_image, 0);
  // Per image, its candidates best first: (num_common, strength) descending,
  // then the pair itself so that the result does not depend on hash order.
  using Ranked = std::tuple<int, long, Pair>;
  std::unordered_map<uint32_t, std::vector<Ranked>> per_image;
  for (const auto& [pair, s] : CountSupport(verified)) {
    if (tried && tried(pair.first, pair.second)) continue;
    const Ranked ranked(-s.num_common, -s.strength, pair);
    per_image[pair.first].push_back(ranked);
    per_image[pair.second].push_back(ranked);
  }
  std::set<Pair> kept;
  for (auto& [image, candidates] : per_image) {
    const size_t n = std::min(candidates.size(),
                              static_cast<size_t>(max_pairs_per_image));
    std::partial_sort(candidates.begin(), candidates.begin() + n,
                      candidates.end());
    for (size_t i = 0; i < n; ++i) kept.insert(std::get<2>(candidates[i]));
  }
  return ImageIdPairs(kept.begin(), kept.end());
}

}  // namespace retrieval
}  // namespace colmap_ext
