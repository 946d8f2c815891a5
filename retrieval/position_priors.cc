#include "retrieval/position_priors.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include <Eigen/Eigenvalues>

#include "util/logging.h"
#include "util/misc.h"

namespace colmap_ext {
namespace retrieval {
namespace {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

// Priors closer than this (m) are one position: a rig's cameras.
constexpr double kSamePosition = 0.01;

// Points lie along one line when their spread across their main axis (the
// standard deviation) is below this share of that along it. Over an
// image's 18 nearest priors: a generated corridor (5 m GPS noise, 24.5 m
// spacing) 0.035-0.044; two strips 35 m apart at 10 m spacing 0.60-0.63; a
// 12 x 3 block, corners included, >= 0.66; the 1,000-image survey >= 0.46;
// brighton_beach 0.89.
constexpr double kLineWidthRatio = 0.15;

bool AlongOneLine(const std::vector<Eigen::Vector2d>& points) {
  if (points.size() < 3) return false;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  for (const auto& p : points) covariance += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(covariance);
  const Eigen::Vector2d variances = solver.eigenvalues();  // increasing
  return variances(1) > 0 &&
         variances(0) < kLineWidthRatio * kLineWidthRatio * variances(1);
}

// Two steps lie on either side of an image when they are at least this far
// from perpendicular (cos 135 degrees): a strip's stations, not the end of
// a strip and the next strip beside it.
constexpr double kOppositeCosine = -0.7;

// The track of an image from the steps to its two nearest priors at other
// positions: through both when they lie on either side (a station inside a
// strip: the line through its neighbours, which halves their GPS noise),
// else towards the nearest (the end of a strip; along a strip the next
// station is the nearest, as forward spacing < side spacing).
Eigen::Vector2d TrackDirection(const std::vector<Eigen::Vector2d>& steps) {
  if (steps.empty()) return Eigen::Vector2d::UnitX();
  if (steps.size() == 2 &&
      steps[0].normalized().dot(steps[1].normalized()) < kOppositeCosine) {
    return (steps[1] - steps[0]).normalized();
  }
  return steps[0].normalized();
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  return values[mid];
}

}  // namespace

bool PriorOptions::Check() const {
  CHECK_OPTION_GT(gate_spacings, 0.0);
  CHECK_OPTION_GE(across_scale, 1.0);
  CHECK_OPTION_GE(min_pairs, 0);
  CHECK_OPTION_GT(min_pairs_share, 0.0);
  CHECK_OPTION_LE(min_pairs_share, 1.0);
  CHECK_OPTION_GT(line_min_pairs_share, 0.0);
  CHECK_OPTION_LE(line_min_pairs_share, 1.0);
  CHECK_OPTION_GT(spacing_neighbors, 0);
  CHECK_OPTION_GT(outlier_spacings, 1.0);
  CHECK_OPTION_GT(max_images_per_position, 0);
  return true;
}

PriorGate::PriorGate(const PriorOptions& options,
                     const std::vector<PositionPrior>& priors)
    : options_(options),
      xy_(priors.size(), Eigen::Vector2d::Zero()),
      usable_(priors.size(), 0),
      rig_(priors.size(), 0),
      on_line_(priors.size(), 0),
      spacing_(priors.size(), 0.0),
      track_(priors.size(), Eigen::Vector2d::UnitX()) {
  CHECK(options.Check());
  summary_.num_images = static_cast<int>(priors.size());
  summary_.gate_spacings = options.gate_spacings;
  summary_.across_scale = options.across_scale;
  for (size_t i = 0; i < priors.size(); ++i) {
    const PositionPrior& p = priors[i];
    // COLMAP stores a missing prior as NULL, which reads back as NaN.
    if (!p || !p->allFinite()) {
      ++summary_.num_missing;
      continue;
    }
    xy_[i] = p->head<2>();
    usable_[i] = 1;
  }
  MarkUnusable(options);
  ComputeRadii(options);
  summary_.num_usable =
      static_cast<int>(std::count(usable_.begin(), usable_.end(), 1));
  // A gate needs the survey's spacing, which needs 3 distinct positions (2
  // priors, or all at one place, have none: every gate would be 0 m).
  const bool enough = summary_.num_usable >= 2 && summary_.median_spacing > 0;
  summary_.active =
      enough && (options.use == PriorUse::kOn ||
                 (options.use == PriorUse::kAuto &&
                  2 * summary_.num_usable >= summary_.num_images));
  for (size_t i = 0; i < priors.size(); ++i) {
    if (Gated(static_cast<int>(i)) && on_line_[i]) ++summary_.num_on_line;
  }
}

// Positions shared by too many images, then priors far from all others.
void PriorGate::MarkUnusable(const PriorOptions& options) {
  std::map<std::pair<int64_t, int64_t>, std::vector<int>> by_position;
  for (size_t i = 0; i < xy_.size(); ++i) {
    if (!usable_[i]) continue;
    const auto key = std::make_pair(
        static_cast<int64_t>(std::llround(xy_[i].x() / kSamePosition)),
        static_cast<int64_t>(std::llround(xy_[i].y() / kSamePosition)));
    by_position[key].push_back(static_cast<int>(i));
  }
  for (const auto& [key, images] : by_position) {
    if (images.size() == 1) continue;
    if (static_cast<int>(images.size()) <= options.max_images_per_position) {
      for (const int i : images) rig_[i] = 1;
      summary_.num_rig += static_cast<int>(images.size());
      continue;
    }
    for (const int i : images) usable_[i] = 0;
    summary_.num_shared += static_cast<int>(images.size());
  }
}

void PriorGate::ComputeRadii(const PriorOptions& options) {
  std::vector<int> ids;
  for (size_t i = 0; i < xy_.size(); ++i) {
    if (usable_[i]) ids.push_back(static_cast<int>(i));
  }
  if (ids.size() < 2) return;
  FloatMatrix points(ids.size(), 2);
  for (size_t k = 0; k < ids.size(); ++k) {
    points.row(k) = xy_[ids[k]].cast<float>().transpose();
  }
  // Exact planar k-NN (faiss); rig cameras at one position take up to
  // max_images_per_position - 1 of the places.
  GlobalIndexOptions index_options;
  index_options.type = IndexType::kExact;
  const std::unique_ptr<GlobalIndex> index = GlobalIndex::Create(index_options);
  index->Build(points);
  const int k = options.spacing_neighbors + options.max_images_per_position;
  const std::vector<std::vector<Neighbor>> near = index->SearchAll(k);
  // Each prior's spacing: the distance to its second nearest neighbour at
  // another position. Along a strip that is the station on its other side;
  // the nearest alone is biased low by GPS noise (the nearer of two noisy
  // neighbours: 12.0 m for stations 17 m apart at 5 m noise, a corridor).
  std::vector<double> spacing(ids.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t a = 0; a < ids.size(); ++a) {
    int distinct = 0;
    for (const Neighbor& n : near[a]) {
      if (n.distance > kSamePosition && ++distinct == 2) {
        spacing[a] = n.distance;
        break;
      }
    }
  }
  std::vector<double> finite;
  for (const double s : spacing) {
    if (std::isfinite(s)) finite.push_back(s);
  }
  summary_.median_spacing = finite.empty() ? 0.0 : Median(finite);
  if (summary_.median_spacing <= 0) return;
  // The first neighbour lies farther than outlier_spacings: nothing near.
  std::vector<char> outlier(ids.size(), 0);
  for (size_t a = 0; a < ids.size(); ++a) {
    const double nearest = near[a].empty() ? 0.0 : near[a].front().distance;
    if (nearest > options.outlier_spacings * summary_.median_spacing) {
      outlier[a] = 1;
      usable_[ids[a]] = 0;
      ++summary_.num_outliers;
    }
  }
  for (size_t a = 0; a < ids.size(); ++a) {
    if (outlier[a]) continue;
    std::vector<double> local;
    if (std::isfinite(spacing[a])) local.push_back(spacing[a]);
    for (const Neighbor& n : near[a]) {
      if (static_cast<int>(local.size()) > options.spacing_neighbors) break;
      if (!outlier[n.id] && std::isfinite(spacing[n.id])) {
        local.push_back(spacing[n.id]);
      }
    }
    const double scale = local.empty() ? summary_.median_spacing : Median(local);
    spacing_[ids[a]] = scale;
    std::vector<Eigen::Vector2d> nearest{xy_[ids[a]]};
    std::vector<Eigen::Vector2d> steps;  // to the two nearest other positions
    for (const Neighbor& n : near[a]) {
      if (outlier[n.id]) continue;
      const Eigen::Vector2d step = xy_[ids[n.id]] - xy_[ids[a]];
      if (steps.size() < 2 && step.norm() > kSamePosition) steps.push_back(step);
      nearest.push_back(xy_[ids[n.id]]);
    }
    track_[ids[a]] = TrackDirection(steps);
    on_line_[ids[a]] = AlongOneLine(nearest) ? 1 : 0;
  }
}

void PriorGate::SetShape(const double gate_spacings, const double across_scale) {
  CHECK_GT(gate_spacings, 0);
  CHECK_GE(across_scale, 1);
  options_.gate_spacings = gate_spacings;
  options_.across_scale = across_scale;
  summary_.gate_spacings = gate_spacings;
  summary_.across_scale = across_scale;
}

bool PriorGate::Gated(const int image) const {
  return Active() && usable_[image] && !rig_[image];
}

Eigen::Vector2d PriorGate::TrackOffset(const int from, const int to) const {
  const Eigen::Vector2d d = xy_[to] - xy_[from];
  const Eigen::Vector2d& t = track_[from];
  return {d.dot(t), t.x() * d.y() - t.y() * d.x()};
}

double PriorGate::FootprintDistance(const int from, const int to) const {
  // Scale 1 is the plain distance exactly (no rounding through the track).
  if (options_.across_scale == 1) return (xy_[to] - xy_[from]).norm();
  const Eigen::Vector2d offset = TrackOffset(from, to);
  return std::hypot(offset.x(), offset.y() / options_.across_scale);
}

bool PriorGate::Passes(const int query, const Neighbor& neighbor) const {
  return usable_[neighbor.id] &&
         FootprintDistance(query, neighbor.id) <= Radius(query);
}

std::vector<Neighbor> PriorGate::Filter(
    const int query, const std::vector<Neighbor>& neighbors) const {
  if (!Gated(query)) return neighbors;
  std::vector<Neighbor> kept;
  for (const Neighbor& n : neighbors) {
    if (Passes(query, n)) kept.push_back(n);
  }
  return kept;
}

std::vector<int> PriorGate::Choose(const int query,
                                   const std::vector<Neighbor>& ranked,
                                   const int cut) const {
  const int first = std::min(cut, static_cast<int>(ranked.size()));
  std::vector<int> chosen;
  if (!Gated(query)) {
    for (int k = 0; k < first; ++k) chosen.push_back(ranked[k].id);
    return chosen;
  }
  const std::vector<Neighbor> passing = Filter(query, ranked);
  // The cut's neighbours that pass are a prefix of `passing` (Filter keeps
  // the ranking's order).
  const auto from_cut = std::count_if(
      ranked.begin(), ranked.begin() + first,
      [&](const Neighbor& n) { return Passes(query, n); });
  for (int k = 0; k < from_cut; ++k) chosen.push_back(passing[k].id);
  const int m = static_cast<int>(passing.size());
  std::vector<int> by_distance(m);
  std::iota(by_distance.begin(), by_distance.end(), 0);
  const auto distance = [&](const int k) {
    return FootprintDistance(query, passing[k].id);
  };
  std::stable_sort(by_distance.begin(), by_distance.end(),
                   [&](const int a, const int b) { return distance(a) < distance(b); });
  std::vector<int> rank_sum(m);
  for (int k = 0; k < m; ++k) rank_sum[k] = k;  // the VLAD rank
  for (int r = 0; r < m; ++r) rank_sum[by_distance[r]] += r;
  std::vector<int> fused(m);
  std::iota(fused.begin(), fused.end(), 0);
  std::stable_sort(fused.begin(), fused.end(), [&](const int a, const int b) {
    return rank_sum[a] < rank_sum[b];
  });
  // The epsilon keeps a product that is a whole number from rounding up
  // (0.28 * 25 = 7.000000000000001).
  const double share =
      OnLine(query) ? options_.LineShare() : options_.min_pairs_share;
  const int top = std::min(options_.min_pairs,
                           static_cast<int>(std::ceil(share * m - 1e-9)));
  for (int r = 0; r < top; ++r) {
    const int id = passing[fused[r]].id;
    if (std::find(chosen.begin(), chosen.end(), id) == chosen.end()) {
      chosen.push_back(id);
    }
  }
  return chosen;
}

}  // namespace retrieval
}  // namespace colmap_ext
