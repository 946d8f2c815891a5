#include "retrieval/position_priors.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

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

// Each prior's spacing: the distance to its second nearest neighbour at
// another position (NaN without one). Along a strip that is the station on
// its other side; the nearest alone is biased low by GPS noise (the nearer
// of two noisy neighbours: 12.0 m for stations 17 m apart at 5 m noise).
std::vector<double> SecondNearestDistances(
    const std::vector<std::vector<Neighbor>>& near) {
  std::vector<double> spacing(near.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t a = 0; a < near.size(); ++a) {
    int distinct = 0;
    for (const Neighbor& n : near[a]) {
      if (n.distance > kSamePosition && ++distinct == 2) {
        spacing[a] = n.distance;
        break;
      }
    }
  }
  return spacing;
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  return values[mid];
}

}  // namespace

bool PriorOptions::Check() const {
  CHECK_OPTION_GT(veto_spacings, 1.0);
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
      spacing_(priors.size(), 0.0) {
  CHECK(options.Check());
  summary_.num_images = static_cast<int>(priors.size());
  summary_.veto_spacings = options.veto_spacings;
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
  ComputeSpacings(options);
  summary_.num_usable =
      static_cast<int>(std::count(usable_.begin(), usable_.end(), 1));
  // A gate needs the survey's spacing, which needs 3 distinct positions (2
  // priors, or all at one place, have none: every gate would be 0 m).
  const bool enough = summary_.num_usable >= 2 && summary_.median_spacing > 0;
  summary_.active =
      enough && (options.use == PriorUse::kOn ||
                 (options.use == PriorUse::kAuto &&
                  2 * summary_.num_usable >= summary_.num_images));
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

void PriorGate::ComputeSpacings(const PriorOptions& options) {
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
  const std::vector<double> spacing = SecondNearestDistances(near);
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
  }
}

bool PriorGate::Gated(const int image) const {
  return Active() && usable_[image] && !rig_[image];
}

bool PriorGate::Vetoed(const int query, const int neighbor) const {
  return Gated(query) && usable_[neighbor] &&
         Distance(query, neighbor) >
             options_.veto_spacings * std::max(spacing_[query], spacing_[neighbor]);
}

std::vector<int> PriorGate::Choose(const int query,
                                   const std::vector<Neighbor>& ranked,
                                   const int cut) const {
  const int first = std::min(cut, static_cast<int>(ranked.size()));
  std::vector<int> chosen;
  for (int k = 0; k < first; ++k) {
    if (!Vetoed(query, ranked[k].id)) chosen.push_back(ranked[k].id);
  }
  return chosen;
}

}  // namespace retrieval
}  // namespace colmap_ext
