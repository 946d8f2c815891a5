#include "retrieval/footprint.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>

#include "util/misc.h"

namespace colmap_ext {
namespace retrieval {
namespace {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

// The fitted footprint must lie within this many local spacings.
constexpr double kMinReach = 0.5;
constexpr double kMaxReach = 100;
// The learned gate's steps (local spacings, and the across scale).
constexpr double kGateStep = 0.05;

// share - s0 (1 - along u)(1 - across v), with u = 1 / L_along and v = 1 /
// L_across: the overlap of two rectangles offset by (along, across).
struct OverlapResidual {
  OverlapResidual(const FootprintSample& sample) : sample(sample) {}

  template <typename T>
  bool operator()(const T* s0, const T* u, const T* v, T* residual) const {
    residual[0] = T(sample.share) - s0[0] * (T(1) - T(sample.along) * u[0]) *
                                        (T(1) - T(sample.across) * v[0]);
    return true;
  }

  const FootprintSample sample;
};

double RoundToStep(const double value) {
  return std::round(value / kGateStep) * kGateStep;
}

}  // namespace

bool FootprintOptions::Check() const {
  CHECK_OPTION_GT(core_spacings, 0.0);
  CHECK_OPTION_GE(reach_margin, 1.0);
  CHECK_OPTION_GT(min_images, 0);
  CHECK_OPTION_GT(min_samples, 0);
  return true;
}

std::vector<FootprintSample> FootprintSamples(
    const PriorGate& gate, const std::vector<IndexedInliers>& verified) {
  struct Seen {
    int image;
    Eigen::Vector2d offset;  // local spacings
    int num_inliers;
  };
  std::vector<Seen> seen;
  std::vector<int> best(gate.Summary().num_images, 0);
  for (const IndexedInliers& pair : verified) {
    if (!gate.Usable(pair.first) || !gate.Usable(pair.second)) continue;
    for (const auto& [from, to] : {std::make_pair(pair.first, pair.second),
                                   std::make_pair(pair.second, pair.first)}) {
      if (!gate.Gated(from) || gate.Spacing(from) <= 0) continue;
      seen.push_back({from, gate.TrackOffset(from, to) / gate.Spacing(from),
                      pair.num_inliers});
      best[from] = std::max(best[from], pair.num_inliers);
    }
  }
  std::vector<FootprintSample> samples;
  samples.reserve(seen.size());
  for (const Seen& s : seen) {
    if (best[s.image] <= 0) continue;
    samples.push_back({s.image, std::abs(s.offset.x()), std::abs(s.offset.y()),
                       static_cast<double>(s.num_inliers) / best[s.image]});
  }
  return samples;
}

std::optional<Footprint> FitFootprint(const std::vector<FootprintSample>& samples,
                                      const FootprintOptions& options) {
  CHECK(options.Check());
  std::vector<int> images;
  for (const FootprintSample& s : samples) images.push_back(s.image);
  std::sort(images.begin(), images.end());
  const int num_images = static_cast<int>(
      std::unique(images.begin(), images.end()) - images.begin());
  if (static_cast<int>(samples.size()) < options.min_samples ||
      num_images < options.min_images) {
    return std::nullopt;
  }
  double max_along = 0;
  double max_across = 0;
  for (const FootprintSample& s : samples) {
    max_along = std::max(max_along, s.along);
    max_across = std::max(max_across, s.across);
  }
  if (max_along <= 0) return std::nullopt;
  // Start beyond every sample: the verified pairs lie inside the footprint.
  const auto within_bounds = [](const double inverse_reach) {
    return std::clamp(inverse_reach, 1 / kMaxReach, 1 / kMinReach);
  };
  double s0 = 1;
  double u = within_bounds(1 / (1.5 * max_along));
  double v = within_bounds(1 / (1.5 * std::max(max_across, max_along)));
  ceres::Problem problem;
  for (const FootprintSample& s : samples) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<OverlapResidual, 1, 1, 1, 1>(
            new OverlapResidual(s)),
        nullptr, &s0, &u, &v);
  }
  for (double* inverse_reach : {&u, &v}) {
    problem.SetParameterLowerBound(inverse_reach, 0, 1 / kMaxReach);
    problem.SetParameterUpperBound(inverse_reach, 0, 1 / kMinReach);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = 100;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (!summary.IsSolutionUsable() || !(s0 > 0)) return std::nullopt;
  Footprint footprint;
  footprint.along = 1 / u;
  footprint.across = std::max(1 / v, footprint.along);
  footprint.num_samples = static_cast<int>(samples.size());
  footprint.num_images = num_images;
  if (!std::isfinite(footprint.along) || footprint.along <= kMinReach ||
      footprint.along >= kMaxReach) {
    return std::nullopt;
  }
  return footprint;
}

PriorOptions LearnedGate(const PriorOptions& base, const Footprint& footprint,
                         const FootprintOptions& options) {
  PriorOptions learned = base;
  learned.gate_spacings =
      std::max(kGateStep, RoundToStep(options.reach_margin * footprint.along));
  learned.across_scale =
      std::max(1.0, RoundToStep(footprint.across / footprint.along));
  return learned;
}

}  // namespace retrieval
}  // namespace colmap_ext
