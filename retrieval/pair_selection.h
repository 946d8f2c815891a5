// Choosing how many retrieved neighbours become match pairs (paper Sec.
// III.C.2, Eqs. (3) and (4); Jiang et al. 2020).
#pragma once

#include <string>
#include <vector>

#include "retrieval/global_index.h"

namespace colmap_ext {
namespace retrieval {

// kAdaptive: power-law fit and mean + k * std line (paper); kFixed: the top
// fixed_num_neighbors.
enum class SelectionMode { kAdaptive, kFixed };

struct PairSelectionOptions {
  SelectionMode mode = SelectionMode::kAdaptive;
  // Neighbours retrieved per image and used for the fit (paper: 300); fewer
  // when the survey has fewer images.
  int num_neighbors = 300;
  // k of the separation line y = mu + k * std (adaptive mode), >= 0. The
  // paper gives none; 0.5 measured best (docs/design.md).
  double std_multiplier = 0.5;
  // Lower bound on the pairs kept per image in adaptive mode, >= 0.
  int min_num_pairs = 0;
  // Pairs kept per image in fixed mode (the paper's comparisons use 30).
  int fixed_num_neighbors = 30;

  [[nodiscard]] bool Check() const;
};

// Eq. (4): s_i = (d_max - d_i) / (d_max - d_min). All ones when the distances
// are all equal.
std::vector<double> DistancesToSimilarities(
    const std::vector<Neighbor>& neighbors);

// Eq. (3): y = a * x^b fitted to scores ranked x = 1, 2, ... (best first).
struct PowerLaw {
  double a = 0;
  double b = 0;
  double operator()(double x) const;
};

// Least squares in log-log space, each point weighted by its score squared so
// that the fit approximates least squares on the scores themselves (zero
// scores carry no weight). Needs >= 2 positive scores; returns a = 1, b = 0
// (a flat line) otherwise.
PowerLaw FitPowerLaw(const std::vector<double>& ranked_scores);

// Number of leading neighbours kept in adaptive mode: those whose score lies
// above the separation line mu + k * std, where mu and std are the mean and
// standard deviation of the fitted score distribution a * x^b over the ranks.
int AdaptiveCutoff(const std::vector<double>& ranked_scores,
                   double std_multiplier);

// The number of leading neighbours of one query to keep under `options`.
int NumPairsToKeep(const PairSelectionOptions& options,
                   const std::vector<Neighbor>& neighbors);

}  // namespace retrieval
}  // namespace colmap_ext
