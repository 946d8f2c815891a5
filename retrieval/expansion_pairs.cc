#include "retrieval/expansion_pairs.h"

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <tuple>
#include <unordered_map>

#include "util/logging.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

namespace {

struct Support {
  long chained = 0;    // keypoints of common neighbours inliers with both
  int num_common = 0;  // common verified neighbours
  long strength = 0;   // sum of the weaker of the two inlier counts
};

using Pair = std::pair<uint32_t, uint32_t>;

Pair Ordered(uint32_t a, uint32_t b) { return a < b ? Pair(a, b) : Pair(b, a); }

// Size of the intersection of two ascending lists.
long CountCommon(const std::vector<uint32_t>& x, const std::vector<uint32_t>& y) {
  long count = 0;
  auto i = x.begin(), j = y.begin();
  while (i != x.end() && j != y.end()) {
    if (*i < *j) {
      ++i;
    } else if (*j < *i) {
      ++j;
    } else {
      ++count;
      ++i;
      ++j;
    }
  }
  return count;
}

// Support of every closing pair neither verified nor tried, over all
// triangles; the chained matches only with `inlier_keypoints`, read one
// image b at a time (each verified pair twice in all).
std::map<Pair, Support> CountSupport(
    const std::vector<VerifiedPair>& verified,
    const std::function<bool(uint32_t, uint32_t)>& tried,
    const InlierKeypoints& inlier_keypoints) {
  std::map<uint32_t, std::vector<std::pair<uint32_t, int>>> adjacency;
  std::set<Pair> is_verified;
  for (const auto& p : verified) {
    if (p.image_id1 == p.image_id2) continue;
    if (!is_verified.insert(Ordered(p.image_id1, p.image_id2)).second) continue;
    adjacency[p.image_id1].emplace_back(p.image_id2, p.num_inliers);
    adjacency[p.image_id2].emplace_back(p.image_id1, p.num_inliers);
  }
  std::map<Pair, Support> support;
  for (const auto& [b, neighbours] : adjacency) {
    // The closing pairs through b, as indices into its neighbours.
    std::vector<std::pair<size_t, size_t>> closing;
    for (size_t i = 0; i < neighbours.size(); ++i) {
      for (size_t j = i + 1; j < neighbours.size(); ++j) {
        const Pair pair = Ordered(neighbours[i].first, neighbours[j].first);
        if (is_verified.count(pair) || (tried && tried(pair.first, pair.second))) {
          continue;
        }
        closing.emplace_back(i, j);
      }
    }
    if (closing.empty()) continue;
    std::vector<std::vector<uint32_t>> keypoints(neighbours.size());
    if (inlier_keypoints) {
      std::vector<bool> needed(neighbours.size(), false);
      for (const auto& [i, j] : closing) needed[i] = needed[j] = true;
      for (size_t i = 0; i < neighbours.size(); ++i) {
        if (needed[i]) keypoints[i] = inlier_keypoints(b, neighbours[i].first);
      }
    }
    for (const auto& [i, j] : closing) {
      Support& s = support[Ordered(neighbours[i].first, neighbours[j].first)];
      ++s.num_common;
      s.strength += std::min(neighbours[i].second, neighbours[j].second);
      if (inlier_keypoints) s.chained += CountCommon(keypoints[i], keypoints[j]);
    }
  }
  return support;
}

}  // namespace

bool ExpansionOptions::Check() const {
  CHECK_OPTION_GT(max_pairs_per_image, 0);
  CHECK_OPTION_GE(min_chained_matches, 0);
  CHECK_OPTION_GT(num_strong_partners, 0);
  CHECK_OPTION_GE(max_follow_up_rounds, 0);
  return true;
}

ImageIdPairs ExpansionCandidates(const std::vector<VerifiedPair>& verified,
                             const ExpansionOptions& options,
                             const std::function<bool(uint32_t, uint32_t)>& tried,
                             const InlierKeypoints& inlier_keypoints,
                             const std::function<bool(uint32_t)>& keeps) {
  CHECK(options.Check());
  const bool chained = options.min_chained_matches > 0;
  CHECK(!chained || inlier_keypoints)
      << "chained matches need the verified pairs' inlier keypoints";
  // Per image, its candidates best first: (chained, num_common, strength)
  // descending, then the pair itself so that the result does not depend on
  // hash order.
  using Ranked = std::tuple<long, int, long, Pair>;
  std::unordered_map<uint32_t, std::vector<Ranked>> per_image;
  for (const auto& [pair, s] :
       CountSupport(verified, tried, chained ? inlier_keypoints : nullptr)) {
    if (s.chained < options.min_chained_matches) continue;
    const Ranked ranked(-s.chained, -s.num_common, -s.strength, pair);
    for (const uint32_t image : {pair.first, pair.second}) {
      if (!keeps || keeps(image)) per_image[image].push_back(ranked);
    }
  }
  std::set<Pair> kept;
  for (auto& [image, candidates] : per_image) {
    const size_t n = std::min(candidates.size(),
                              static_cast<size_t>(options.max_pairs_per_image));
    std::partial_sort(candidates.begin(), candidates.begin() + n,
                      candidates.end());
    for (size_t i = 0; i < n; ++i) kept.insert(std::get<3>(candidates[i]));
  }
  return ImageIdPairs(kept.begin(), kept.end());
}

std::vector<uint32_t> ImagesGainingStrongPartners(
    const std::vector<VerifiedPair>& before,
    const std::vector<VerifiedPair>& added, const int num_strong) {
  CHECK_GT(num_strong, 0);
  std::set<Pair> known;
  std::unordered_map<uint32_t, std::vector<int>> inliers;
  for (const auto& p : before) {
    if (p.image_id1 == p.image_id2) continue;
    if (!known.insert(Ordered(p.image_id1, p.image_id2)).second) continue;
    inliers[p.image_id1].push_back(p.num_inliers);
    inliers[p.image_id2].push_back(p.num_inliers);
  }
  // Each image's num_strong-th strongest partner before (none: -1).
  std::unordered_map<uint32_t, int> bar;
  for (auto& [image, counts] : inliers) {
    if (counts.size() < static_cast<size_t>(num_strong)) continue;
    std::nth_element(counts.begin(), counts.begin() + (num_strong - 1),
                     counts.end(), std::greater<int>());
    bar[image] = counts[num_strong - 1];
  }
  std::set<uint32_t> gaining;
  for (const auto& p : added) {
    if (p.image_id1 == p.image_id2) continue;
    if (known.count(Ordered(p.image_id1, p.image_id2))) continue;
    for (const uint32_t image : {p.image_id1, p.image_id2}) {
      const auto it = bar.find(image);
      if (it == bar.end() || p.num_inliers > it->second) gaining.insert(image);
    }
  }
  return std::vector<uint32_t>(gaining.begin(), gaining.end());
}

}  // namespace retrieval
}  // namespace colmap_ext
