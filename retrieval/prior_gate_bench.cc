// Not a test: the cost of the position-prior gate at survey scale, per
// image (building the gate: spacings by exact planar k-NN; choosing each
// image's pairs from 300 ranked neighbours).
//   build/retrieval/prior_gate_bench [NUM_IMAGES]
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <random>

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
  const PriorGate gate(PriorOptions(), priors);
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
  return 0;
}
