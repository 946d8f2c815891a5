// Position priors (GPS) fused with the VLAD ranking: each image's retrieved
// neighbours are gated to those whose prior lies within a radius that scales
// with the survey's own spacing around the image, and the descriptor ranks
// what is left (the paper's adaptive cut, topped up to min_pairs). The priors only
// veto; they never add a pair the descriptor did not rank, so rig cameras
// that share one position but see other ground are still told apart by
// their VLADs. Images without a usable prior keep the VLAD-only selection.
// Not in the paper; measured in docs/benchmarks.md ("Pairs from priors").
#pragma once

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "retrieval/global_index.h"

namespace colmap_ext {
namespace retrieval {

// kAuto: use the priors when at least half of the images have a usable one.
enum class PriorUse { kAuto, kOn, kOff };

struct PriorOptions {
  PriorUse use = PriorUse::kAuto;
  // Gate radius in local spacings (> 0): a neighbour is kept when its prior
  // lies within this many times the image's local spacing, measured as
  // FootprintDistance (across_scale). 2: the near pairs, nearly all of which
  // verify (brighton 41 of 41, the generated surveys 162 of 162, 156 of
  // 156); the match-graph expansion then reaches the rest through their
  // verified matches (docs/design.md, Expansion by chained matches).
  double gate_spacings = 2;
  // An image's ground is wider across its track than along it (the image's
  // width lies across the flight line): the part of a distance across the
  // image's track (PriorGate::Track) counts this many times less (>= 1;
  // 1: the plain planar distance).
  double across_scale = 1;
  // Adaptive selection: the paper's cut on the whole ranking, less the
  // neighbours the gate vetoes, topped up to the best min_pairs that pass
  // (>= 0; fewer only when fewer pass). 15 reaches a strong-partner recall
  // (K = 10) of 0.98 on the generated surveys (docs/benchmarks.md).
  int min_pairs = 15;
  // The floor is also at most this share (0, 1] of the neighbours that pass
  // the gate (rounded up): where few pass (a corridor, one strip) many of
  // them lie beyond the image's overlap, and topping up to min_pairs would
  // match them all. 1 (no cap) by default: 0.8 cost the 40-image test
  // survey recall@10 (0.976 < 0.98) in one fresh-clone run; 0.55 gives a
  // generated corridor precision 0.972 at recall@5 0.988 (0.669 without);
  // docs/design.md, Pairs from position priors, rule 4.
  double min_pairs_share = 1;
  // Where an image's nearest priors lie along one line (a corridor: one
  // strip), the floor is at most this share (0, 1] of those that pass,
  // rounded up: a strip image overlaps only its nearest few of the ~2 x
  // gate_spacings that pass. 0.55 gives a generated corridor precision
  // 0.972 at recall@5 0.988 (1: 0.669 at 1.000); blocks, their edges and
  // corners, and two strips are not on a line (docs/design.md, Pairs from
  // position priors, rule 4).
  double line_min_pairs_share = 0.55;
  // The floor's share for an image on a line: the smaller of the two.
  double LineShare() const {
    return std::min(min_pairs_share, line_min_pairs_share);
  }
  // Local spacing: the median spacing (distance to the second nearest prior
  // at another position) over this many nearest images (> 0), so that
  // flights at other heights get their own scale.
  int spacing_neighbors = 8;
  // A prior farther than this many survey spacings from every other prior
  // is an outlier (> 1): the image is treated as having none.
  double outlier_spacings = 50;
  // More images than this at exactly one position (> 0) is a placeholder
  // (a camera without a fix writing one value), not a rig: no prior.
  int max_images_per_position = 10;

  [[nodiscard]] bool Check() const;
};

// One image's prior in a local metric frame (metres, x east, y north, z up),
// or none.
using PositionPrior = std::optional<Eigen::Vector3d>;

struct PriorGateSummary {
  int num_images = 0;
  int num_usable = 0;
  int num_missing = 0;   // no prior, or not finite (COLMAP's NULL)
  int num_shared = 0;    // at a position shared by too many images
  int num_outliers = 0;  // far from every other prior
  // Usable, but at a position shared with other images (2 up to
  // max_images_per_position): the cameras of a rig, typically oblique ones,
  // whose ground lies far from the position. Not gated: the VLAD alone
  // chooses their pairs (on a 5-camera oblique survey the gate cost recall
  // and the distance-ranked floor precision; docs/design.md).
  int num_rig = 0;
  // Gated, with the nearest priors along one line (line_min_pairs_share).
  int num_on_line = 0;
  double median_spacing = 0;  // m, of the usable priors' spacings
  double gate_spacings = 0;   // the gate's options (PriorOptions)
  double across_scale = 1;
  bool active = false;  // the gate is used (PriorUse and num_usable decide)
};

// Which neighbours pass the gate. Planar (x, y) distances, as COLMAP's
// spatial_matcher with ignore_z: the height of a GPS fix is its worst axis;
// across an image's track they count across_scale times less.
class PriorGate {
 public:
  // `priors[i]` belongs to image i (the FeatureSource's order).
  PriorGate(const PriorOptions& options, const std::vector<PositionPrior>& priors);

  const PriorGateSummary& Summary() const { return summary_; }
  bool Active() const { return summary_.active; }
  bool Usable(int image) const { return usable_[image] != 0; }
  // Whether the image's nearest priors lie along one line (a corridor).
  bool OnLine(int image) const { return on_line_[image] != 0; }
  // Whether the gate chooses this image's pairs: active, usable, no rig.
  bool Gated(int image) const;
  // The gate radius around image `image` (m): gate_spacings x Spacing(); 0
  // when it has no usable prior.
  double Radius(int image) const {
    return options_.gate_spacings * spacing_[image];
  }
  // Another shape for the same layout (the learned gate of
  // retrieval/footprint.h): gate_spacings (> 0) and across_scale (>= 1)
  // replace the options'; spacings, tracks and usable priors stay.
  void SetShape(double gate_spacings, double across_scale);
  // The image's local spacing (m): the median over it and its
  // spacing_neighbors nearest of the distance to the second nearest prior at
  // another position; 0 when it has no usable prior.
  double Spacing(int image) const { return spacing_[image]; }
  // Unit direction of the image's track: through its two nearest priors at
  // other positions when they lie on either side of it, else towards the
  // nearest ((1, 0) when it has none).
  const Eigen::Vector2d& Track(int image) const { return track_[image]; }
  // `to`'s prior from `from`'s (m, planar): its components along and
  // across Track(from).
  Eigen::Vector2d TrackOffset(int from, int to) const;
  // The planar distance from `from`'s prior to `to`'s, its component across
  // Track(from) divided by options.across_scale.
  double FootprintDistance(int from, int to) const;

  // The neighbours of `query` that pass: all of them when the query is not
  // Gated(); otherwise those with a usable prior within Radius(query), in
  // their order.
  std::vector<Neighbor> Filter(int query,
                               const std::vector<Neighbor>& neighbors) const;

  // The adaptive selection with priors: of `ranked` (the query's VLAD
  // neighbours, nearest first), the first `cut` (the paper's cut) that pass,
  // and the best that pass (min_pairs, at most min_pairs_share of them, or
  // line_min_pairs_share where OnLine(query)) when
  // ranked by the sum of their VLAD
  // rank and their distance rank (either alone misjudges: the descriptor on
  // repetitive ground, the distance on rig cameras that look elsewhere).
  // Not Gated(): the first `cut`. Neighbour ids, no duplicates.
  std::vector<int> Choose(int query, const std::vector<Neighbor>& ranked,
                          int cut) const;

 private:
  // Whether `neighbor` lies within the gate of `query` (which is Gated()).
  bool Passes(int query, const Neighbor& neighbor) const;
  void MarkUnusable(const PriorOptions& options);
  void ComputeRadii(const PriorOptions& options);

  PriorOptions options_;
  std::vector<Eigen::Vector2d> xy_;
  std::vector<char> usable_;
  std::vector<char> rig_;
  std::vector<char> on_line_;
  std::vector<double> spacing_;
  std::vector<Eigen::Vector2d> track_;
  PriorGateSummary summary_;
};

}  // namespace retrieval
}  // namespace colmap_ext
