#include "retrieval/pair_selection.h"

#include <algorithm>
#include <cmath>

#include "util/logging.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool PairSelectionOptions::Check() const {
  CHECK_OPTION_GT(num_neighbors, 0);
  CHECK_OPTION_GE(std_multiplier, 0.0);
  CHECK_OPTION_GE(min_num_pairs, 0);
  CHECK_OPTION_GT(fixed_num_neighbors, 0);
  CHECK_OPTION_LE(min_num_pairs, num_neighbors);
  CHECK_OPTION_LE(fixed_num_neighbors, num_neighbors);
  return true;
}

std::vector<double> DistancesToSimilarities(
    const std::vector<Neighbor>& neighbors) {
  std::vector<double> scores(neighbors.size(), 1.0);
  if (neighbors.empty()) {
    return scores;
  }
  double d_min = neighbors.front().distance;
  double d_max = d_min;
  for (const Neighbor& n : neighbors) {
    d_min = std::min<double>(d_min, n.distance);
    d_max = std::max<double>(d_max, n.distance);
  }
  if (d_max - d_min <= 0) {
    return scores;
  }
  for (size_t i = 0; i < neighbors.size(); ++i) {
    scores[i] = (d_max - neighbors[i].distance) / (d_max - d_min);
  }
  return scores;
}

double PowerLaw::operator()(const double x) const { return a * std::pow(x, b); }

PowerLaw FitPowerLaw(const std::vector<double>& ranked_scores) {
  // Weighted linear regression of log y on log x.
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  int num_points = 0;
  for (size_t i = 0; i < ranked_scores.size(); ++i) {
    const double y = ranked_scores[i];
    if (y <= 0) {
      continue;
    }
    const double w = y * y;
    const double lx = std::log(static_cast<double>(i + 1));
    const double ly = std::log(y);
    sw += w;
    sx += w * lx;
    sy += w * ly;
    sxx += w * lx * lx;
    sxy += w * lx * ly;
    ++num_points;
  }
  PowerLaw fit;
  const double denom = sw * sxx - sx * sx;
  if (num_points < 2 || denom <= 0) {
    fit.a = 1;
    fit.b = 0;
    return fit;
  }
  fit.b = (sw * sxy - sx * sy) / denom;
  fit.a = std::exp((sy - fit.b * sx) / sw);
  return fit;
}

int AdaptiveCutoff(const std::vector<double>& ranked_scores,
                   const double std_multiplier) {
  const int m = static_cast<int>(ranked_scores.size());
  if (m == 0) {
    return 0;
  }
  // The line comes from the fitted score distribution, which smooths the
  // noisy tail of unrelated images.
  const PowerLaw fit = FitPowerLaw(ranked_scores);
  double mean = 0;
  for (int x = 1; x <= m; ++x) mean += fit(x);
  mean /= m;
  double var = 0;
  for (int x = 1; x <= m; ++x) var += (fit(x) - mean) * (fit(x) - mean);
  // A flat fit (fewer than two neighbours with a positive score, as in a
  // survey of two or three images) separates nothing: keep them all.
  if (var <= 0) return m;
  const double line = mean + std_multiplier * std::sqrt(var / m);
  // Scores of neighbours sorted by distance never increase, so those above
  // the line form a prefix.
  int cutoff = 0;
  while (cutoff < m && ranked_scores[cutoff] > line) {
    ++cutoff;
  }
  return cutoff;
}

int NumPairsToKeep(const PairSelectionOptions& options,
                   const std::vector<Neighbor>& neighbors) {
  const int available = static_cast<int>(neighbors.size());
  if (options.mode == SelectionMode::kFixed) {
    return std::min(options.fixed_num_neighbors, available);
  }
  const int cutoff =
      AdaptiveCutoff(DistancesToSimilarities(neighbors), options.std_multiplier);
  return std::min(std::max(cutoff, options.min_num_pairs), available);
}

}  // namespace retrieval
}  // namespace colmap_ext
