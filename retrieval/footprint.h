// How far an image's ground reaches, learned from the survey's own verified
// pairs (issue 13; docs/design.md, "The learned footprint"). Two nadir images
// whose footprints are rectangles L_along x L_across, offset by (a, c) in the
// first image's frame (along and across its track), share the fraction
// (1 - a / L_along)(1 - c / L_across) of their ground, and the inliers of
// the pair fall roughly in proportion. The pairs of a first, narrow gate
// (well inside every image's overlap, so they verify) sample that curve near
// its top; the fit extrapolates where it reaches zero. The spacing of the
// priors alone cannot tell that: the reach along a track is about
// 1 / (1 - forward overlap) spacings, and the overlap is not in the priors.
#pragma once

#include <optional>
#include <vector>

#include "retrieval/position_priors.h"

namespace colmap_ext {
namespace retrieval {

struct FootprintOptions {
  // Learn the gate from the first round's verified pairs (true), or use the
  // fixed PriorOptions::gate_spacings and across_scale (false: the default
  // since the match-graph expansion chains the near pairs' matches to the
  // rest, docs/design.md).
  bool learn = false;
  // The first round's gate radius in local spacings (> 0): pairs this near
  // verify on every survey measured (65 % forward overlap and up), so
  // learning costs no failing pair.
  double core_spacings = 2;
  // The learned gate reaches this many times (>= 1) the fitted zero-overlap
  // distance: pairs just short of it share little ground but can still be
  // an image's strong partners (brighton: 1.1 reaches recall@5 1.000, 1.0
  // 0.948; docs/design.md).
  double reach_margin = 1.1;
  // Fewest images with verified first-round pairs, and fewest samples
  // (pairs seen from either image), for a fit (> 0); fewer: the fixed gate.
  int min_images = 5;
  int min_samples = 20;

  [[nodiscard]] bool Check() const;
};

// A pair as indices into the FeatureSource (as PriorGate), with its inliers.
struct IndexedInliers {
  int first = 0;
  int second = 0;
  int num_inliers = 0;
};

// One verified pair seen from one of its images: the other's offset along
// and across the image's track in the image's local spacings (>= 0), and the
// pair's inliers as a share of that image's best sampled pair (0, 1].
struct FootprintSample {
  int image = 0;
  double along = 0;
  double across = 0;
  double share = 0;
};

// The fitted zero-overlap distances, in local spacings.
struct Footprint {
  double along = 0;
  double across = 0;
  int num_samples = 0;
  int num_images = 0;
};

// Samples from every pair of `verified` seen from each of its images that
// the gate chooses (PriorGate::Gated); pairs with a partner without a usable
// prior are left out.
std::vector<FootprintSample> FootprintSamples(
    const PriorGate& gate, const std::vector<IndexedInliers>& verified);

// Least squares (Ceres) of share = s0 (1 - along / L_along)(1 - across /
// L_across) over the samples. None when there are too few (options), or
// the fit does not end at a finite footprint within (0.5, 100) spacings
// along its track; `across` below `along` (a corridor, where nothing lies
// across) is raised to `along`.
std::optional<Footprint> FitFootprint(
    const std::vector<FootprintSample>& samples, const FootprintOptions& options);

// The prior options of the learned gate: gate_spacings reach_margin x
// footprint.along (to 0.05), across_scale footprint.across / along (to
// 0.05, >= 1). Rounded so that the few inliers a rerun's verification may
// differ by do not move the gate.
PriorOptions LearnedGate(const PriorOptions& base, const Footprint& footprint,
                         const FootprintOptions& options);

}  // namespace retrieval
}  // namespace colmap_ext
