// Match-graph expansion after retrieval: pairs that close a triangle of
// verified pairs (A-B and B-C verified, A-C not tried yet), as COLMAP's
// transitive_matcher chooses them, ranked and capped per image so that a
// large survey does not get all neighbours of neighbours. By default a
// candidate must also be chained by the verified matches: keypoints of B
// that are inliers of both A-B and B-C are the same scene points seen from
// A and C, so their count predicts whether A-C verifies (docs/design.md,
// Expansion by chained matches).
// Not part of the paper: an option that trades matching time for recall
// (docs/benchmarks.md, docs/design.md).
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

// The keypoints (indices) of image `b` among the verified inlier matches of
// the pair (b, a), sorted ascending.
using InlierKeypoints =
    std::function<std::vector<uint32_t>(uint32_t b, uint32_t a)>;

struct ExpansionOptions {
  // Candidates kept per image and round, best first, > 0.
  int max_pairs_per_image = 8;
  // A candidate (a, c) needs at least this many chained matches, summed
  // over its common neighbours b: keypoints of b that are verified inliers
  // with both a and c (>= 0; 0: the triangles alone, ranked by how many
  // neighbours they share). 30, twice the inliers a pair needs to verify:
  // replayed on seven surveys it keeps the strong partners that 15 keeps at
  // a higher precision; 40 starts to lose them (docs/design.md).
  int min_chained_matches = 30;
  // After the rounds every image takes, further rounds for the images whose
  // last round gave them a partner among their num_strong_partners
  // strongest (ImagesGainingStrongPartners), > 0: an image whose strong
  // partners lie beyond two triangles (across an orbit) keeps expanding
  // while one that has its strong partners stops (docs/design.md, Expansion
  // until the strong partners are found).
  int num_strong_partners = 10;
  // At most this many such rounds, >= 0 (0: none).
  int max_follow_up_rounds = 8;

  [[nodiscard]] bool Check() const;
};

// Candidates (a, c), a < c, with a common verified neighbour b, that are not
// verified themselves and for which `tried(a, c)` is false. A candidate's
// rank: its chained matches (when options.min_chained_matches > 0, which
// needs `inlier_keypoints`), then its number of common verified neighbours,
// then the sum over them of min(inliers(a, b), inliers(b, c)). Every image
// keeps its best options.max_pairs_per_image candidates; a pair is kept when
// either of its images keeps it. With `keeps`, only the images it is true of
// keep candidates. Sorted by (a, c).
ImageIdPairs ExpansionCandidates(const std::vector<VerifiedPair>& verified,
                             const ExpansionOptions& options,
                             const std::function<bool(uint32_t, uint32_t)>& tried,
                             const InlierKeypoints& inlier_keypoints = nullptr,
                             const std::function<bool(uint32_t)>& keeps = nullptr);

// The images, ascending, to which one of the `added` verified pairs gives a
// partner among their `num_strong` strongest: more inliers than their
// num_strong-th strongest partner in `before`, or any partner when `before`
// gives them fewer than num_strong. Pairs of `added` already in `before`
// and self pairs count for nothing.
std::vector<uint32_t> ImagesGainingStrongPartners(
    const std::vector<VerifiedPair>& before,
    const std::vector<VerifiedPair>& added, int num_strong);

}  // namespace retrieval
}  // namespace colmap_ext
