// Not a test: the cost of the position-prior gate at survey scale, per
// image (building the gate: spacings by exact planar k-NN; choosing each
// image's pairs from 300 ranked neighbours), and of learning it
// (retrieval/footprint.h: the samples of every pair within 2 spacings, the
// fit, and the gate reshaped).
//   build/retrieval/prior_gate_bench [NUM_IMAGES]
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <random>

#include "retrieval/footprint.h"
#include "retrieval/position_priors.h"

int main(int argc, char** argv) {
  using namespace colmap_ext::retrieval;
  const int n = argc > 1 ? std::atoi(argv[1]) : 20000;
  const int columns = 200;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 5);
  std::vector<PositionPrior> priors;
  for (int i = 0; i < n; ++i) {
    priors.emplace_back(Eigen::Vector3d(17.0 * (i % columns) + noise(rng),
                                        34.0 * (i / columns) + noise(rng), 100));
  }
  // Ranked neighbours as a retrieval returns them: the spatially nearest
  // images in a shuffled order (what the gate sees does not matter for
  // its cost), 300 per image.
  std::vector<std::vector<Neighbor>> ranked(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 300; ++k) {
      const int id = (i + k * 7 + 1) % n;
      ranked[i].push_back({id, static_cast<float>(k)});
    }
    std::shuffle(ranked[i].begin(), ranked[i].end(), rng);
  }
  const auto t0 = std::chrono::steady_clock::now();
  PriorGate gate(PriorOptions(), priors);
  const auto t1 = std::chrono::steady_clock::now();
  size_t pairs = 0;
  for (int i = 0; i < n; ++i) pairs += gate.Choose(i, ranked[i], 20).size();
  const auto t2 = std::chrono::steady_clock::now();
  const double build = std::chrono::duration<double>(t1 - t0).count();
  const double choose = std::chrono::duration<double>(t2 - t1).count();
  std::cout << n << " images: gate built in " << build << " s, pairs chosen in "
            << choose << " s; " << 1000 * (build + choose) / n
            << " ms per image (" << pairs << " neighbours kept; median spacing "
            << gate.Summary().median_spacing << " m)" << std::endl;

  // The learned gate: a first round of every pair within 2 spacings, with
  // the inliers of footprints 4.5 x 6 spacings of 17 m.
  std::vector<IndexedInliers> verified;
  for (int i = 0; i < n; ++i) {
    for (const int j : {i + 1, i + 2, i + columns, i + columns + 1}) {
      if (j >= n || !gate.Usable(i) || !gate.Usable(j)) continue;
      const Eigen::Vector2d d =
          (priors[j]->head<2>() - priors[i]->head<2>()).cwiseAbs() / 17.0;
      const double share = std::max(0.0, 1 - d.x() / 4.5) * std::max(0.0, 1 - d.y() / 6);
      if (share > 0.05) verified.push_back({i, j, static_cast<int>(2000 * share)});
    }
  }
  const auto t3 = std::chrono::steady_clock::now();
  const auto samples = FootprintSamples(gate, verified);
  const auto footprint = FitFootprint(samples, FootprintOptions());
  const auto t4 = std::chrono::steady_clock::now();
  if (!footprint) {
    std::cerr << "no footprint fitted" << std::endl;
    return 1;
  }
  const PriorOptions learned =
      LearnedGate(PriorOptions(), *footprint, FootprintOptions());
  gate.SetShape(learned.gate_spacings, learned.across_scale);
  for (int i = 0; i < n; ++i) pairs += gate.Choose(i, ranked[i], 20).size();
  const auto t5 = std::chrono::steady_clock::now();
  const double fit = std::chrono::duration<double>(t4 - t3).count();
  const double again = std::chrono::duration<double>(t5 - t4).count();
  std::cout << "learned gate: " << samples.size() << " samples fitted in " << fit
            << " s (footprint " << footprint->along << " x " << footprint->across
            << " spacings), gate reshaped and pairs chosen again in " << again
            << " s; " << 1000 * (fit + again) / n << " ms per image" << std::endl;
  return 0;
}
