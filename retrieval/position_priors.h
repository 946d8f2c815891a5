// Position priors (GPS) added to the VLAD selection. The priors only veto
// pairs that cannot overlap: each image keeps the paper's adaptive cut, less
// the neighbours whose priors lie farther than veto_spacings local spacings
// (no nadir pair overlaps there). The reach is the survey's own: the local
// spacing of the priors around the image. They never cap nor add to what the
// descriptor keeps, so a dense survey, relief and two flight heights keep
// their strong pairs, and the pairs are never more than without priors; rig
// cameras that share one position but see other ground are chosen by their
// VLADs alone. Images without a usable prior keep the VLAD-only selection.
// Not in the paper; the survey matrix of docs/benchmarks.md measures it.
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
  // The veto's reach in local spacings (> 1): a neighbour whose
  // prior lies farther than this many times the larger local spacing of the
  // two images is dropped. A nadir footprint is spacing / (1 - overlap)
  // long, so 30 spacings is beyond the diagonal of any footprint up to
  // 95 / 90 % overlap.
  double veto_spacings = 30;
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
  // chooses their pairs.
  int num_rig = 0;
  double median_spacing = 0;  // m, of the usable priors' spacings
  double veto_spacings = 0;  // the option (PriorOptions)
  bool active = false;  // the gate is used (PriorUse and num_usable decide)
};

// Which neighbours the priors veto. Planar (x, y) distances, as
// COLMAP's spatial_matcher with ignore_z: the height of a GPS fix is its
// worst axis.
class PriorGate {
 public:
  // `priors[i]` belongs to image i (the FeatureSource's order).
  PriorGate(const PriorOptions& options, const std::vector<PositionPrior>& priors);

  const PriorGateSummary& Summary() const { return summary_; }
  bool Active() const { return summary_.active; }
  bool Usable(int image) const { return usable_[image] != 0; }
  // Whether the priors choose this image's pairs: active, usable, no rig.
  bool Gated(int image) const;
  // The image's local spacing (m): the median over it and its
  // spacing_neighbors nearest of the distance to the second nearest prior at
  // another position; 0 when it has no usable prior.
  double Spacing(int image) const { return spacing_[image]; }
  // The planar distance (m) between two images' priors.
  double Distance(int a, int b) const { return (xy_[b] - xy_[a]).norm(); }
  // Whether `neighbor` is dropped from `query`'s pairs: both usable, the
  // query Gated(), farther apart than veto_spacings x the larger Spacing().
  bool Vetoed(int query, int neighbor) const;

  // The adaptive selection with priors: of `ranked` (the query's VLAD
  // neighbours, nearest first), the first `cut` (the paper's cut) that are
  // not Vetoed(). Not Gated(): the first `cut`. Neighbour ids, in rank order.
  std::vector<int> Choose(int query, const std::vector<Neighbor>& ranked,
                          int cut) const;

 private:
  void MarkUnusable(const PriorOptions& options);
  void ComputeSpacings(const PriorOptions& options);

  PriorOptions options_;
  std::vector<Eigen::Vector2d> xy_;
  std::vector<char> usable_;
  std::vector<char> rig_;
  std::vector<double> spacing_;
  PriorGateSummary summary_;
};

}  // namespace retrieval
}  // namespace colmap_ext
