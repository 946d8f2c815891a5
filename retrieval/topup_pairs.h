// The top-up after the match-graph expansion (not in the paper): an image
// that is still weakly connected, with fewer verified partners than asked,
// gets candidates from its own VLAD ranking, past the adaptive cut. The
// candidates are meant for the geometric pretest (pair_pretest.h): the
// images left weakest find their missing strong partners past the cut, among
// candidates most of which fail (docs/benchmarks.md, "A geometric pretest").
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

struct TopUpOptions {
  // Images with fewer verified partners than this are weak, >= 0 (0: none
  // is, not even those below) ...
  int min_partners = 8;
  // ... if they also have fewer than this share of the median count of
  // their partners' own partners, in [0, 1] (0: min_partners alone). An
  // image in a strip has fewer partners than one in a block, as have its
  // neighbours: it is not weak, only the survey is narrow there (in one
  // strip only its two ends are weak).
  double partner_ratio = 0.75;
  // A pair with a weak image is a candidate when either image has the other
  // among its this many most similar images by VLAD, > 0 (as the pairs of
  // a fixed top-N retrieval), unless it was tried already.
  int num_neighbors = 30;

  [[nodiscard]] bool Check() const;
};

// The top-up candidates, each pair once (first < second), in the order of
// `images` and then of each one's ranking. `ranked(image, count)` gives an
// image's `count` most similar images, best first; `tried(a, b)` whether a
// pair was matched or chosen already. An image without partners is weak,
// and so is every image outside the largest connected part of the verified
// pairs' graph (min_partners > 0). `num_weak_images`, if given, counts the
// weak images.
ImageIdPairs TopUpCandidates(
    const std::vector<uint32_t>& images, const std::vector<VerifiedPair>& verified,
    const TopUpOptions& options,
    const std::function<std::vector<uint32_t>(uint32_t image, int count)>& ranked,
    const std::function<bool(uint32_t, uint32_t)>& tried,
    int* num_weak_images = nullptr);

}  // namespace retrieval
}  // namespace colmap_ext
