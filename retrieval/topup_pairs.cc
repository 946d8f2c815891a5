#include "retrieval/topup_pairs.h"

#include <algorithm>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "util/logging.h"
#include "util/math.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool TopUpOptions::Check() const {
  CHECK_OPTION_GE(min_partners, 0);
  CHECK_OPTION_GE(partner_ratio, 0);
  CHECK_OPTION_LE(partner_ratio, 1);
  CHECK_OPTION_GT(num_neighbors, 0);
  return true;
}

namespace {

// The images of `images` outside the largest connected part of the graph of
// `verified` pairs (the first of the largest when several are as large).
std::unordered_set<uint32_t> OutsideLargestPart(
    const std::vector<uint32_t>& images, const std::vector<VerifiedPair>& verified) {
  std::unordered_map<uint32_t, uint32_t> parent;
  for (const uint32_t image : images) parent[image] = image;
  const auto find = [&parent](uint32_t image) {
    while (parent[image] != image) image = parent[image] = parent[parent[image]];
    return image;
  };
  for (const VerifiedPair& pair : verified) {
    if (!parent.count(pair.image_id1) || !parent.count(pair.image_id2)) continue;
    parent[find(pair.image_id1)] = find(pair.image_id2);
  }
  std::unordered_map<uint32_t, size_t> size;
  uint32_t largest = images.empty() ? 0 : find(images.front());
  for (const uint32_t image : images) {
    const uint32_t root = find(image);
    if (++size[root] > size[largest]) largest = root;
  }
  std::unordered_set<uint32_t> outside;
  for (const uint32_t image : images) {
    if (find(image) != largest) outside.insert(image);
  }
  return outside;
}

}  // namespace

ImageIdPairs TopUpCandidates(
    const std::vector<uint32_t>& images, const std::vector<VerifiedPair>& verified,
    const TopUpOptions& options,
    const std::function<std::vector<uint32_t>(uint32_t image, int count)>& ranked,
    const std::function<bool(uint32_t, uint32_t)>& tried,
    int* num_weak_images) {
  CHECK(options.Check());
  std::unordered_map<uint32_t, std::vector<uint32_t>> partners;
  for (const VerifiedPair& pair : verified) {
    if (pair.image_id1 == pair.image_id2) continue;
    partners[pair.image_id1].push_back(pair.image_id2);
    partners[pair.image_id2].push_back(pair.image_id1);
  }
  const auto count = [&partners](const uint32_t image) {
    const auto it = partners.find(image);
    return it == partners.end() ? size_t{0} : it->second.size();
  };
  // Images cut off from the largest part are weak however many partners
  // they have among themselves (a second flight at another height that no
  // pair joins to the first).
  std::unordered_set<uint32_t> weak;
  if (options.min_partners > 0) weak = OutsideLargestPart(images, verified);
  for (const uint32_t image : images) {
    const size_t n = count(image);
    if (static_cast<int>(n) >= options.min_partners) continue;
    if (n > 0 && options.partner_ratio > 0) {
      std::vector<size_t> theirs;
      for (const uint32_t other : partners.at(image)) theirs.push_back(count(other));
      if (static_cast<double>(n) >= options.partner_ratio * colmap::Median(theirs)) {
        continue;
      }
    }
    weak.insert(image);
  }
  ImageIdPairs candidates;
  std::set<std::pair<uint32_t, uint32_t>> seen;
  if (!weak.empty()) {
    for (const uint32_t image : images) {
      const bool image_weak = weak.count(image) > 0;
      for (const uint32_t other : ranked(image, options.num_neighbors)) {
        if (other == image || (!image_weak && weak.count(other) == 0) ||
            tried(image, other)) {
          continue;
        }
        const auto pair = std::minmax(image, other);
        if (seen.insert(pair).second) candidates.push_back(pair);
      }
    }
  }
  const int num_weak = static_cast<int>(weak.size());
  if (num_weak_images) *num_weak_images = num_weak;
  return candidates;
}

}  // namespace retrieval
}  // namespace colmap_ext
