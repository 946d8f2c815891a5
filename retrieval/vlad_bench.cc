// Measures the per-image cost of the VLAD stage (the hot loop of retrieval):
// nearest-word assignment of an image's descriptors to the codebook
// (Codebook::Assign, and faiss's IndexFlatL2 search it replaced, with the
// share of labels on which they agree) and the residual aggregation, on one
// thread, for several feature counts.
//
// usage: vlad_bench [F ...]   (default 2000 8192)
#include <faiss/IndexFlat.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <random>
#include <vector>

#include "retrieval/vlad.h"

using namespace colmap_ext::retrieval;

namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// SIFT-like rows: non-negative, integer-valued, norm about 512.
FloatMatrix SiftLike(int n, std::mt19937* rng) {
  std::gamma_distribution<float> gamma(0.6f, 1.0f);
  FloatMatrix m(n, 128);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < 128; ++j) m(i, j) = gamma(*rng);
    m.row(i) *= 512.0f / m.row(i).norm();
    m.row(i) = m.row(i).array().round().min(255.0f);
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> counts;
  for (int i = 1; i < argc; ++i) counts.push_back(std::atoi(argv[i]));
  if (counts.empty()) counts = {2000, 8192};
  omp_set_num_threads(1);
  std::mt19937 rng(7);
  CodebookOptions options;
  const Codebook codebook = Codebook::Train(options, SiftLike(256 * 40, &rng));
  faiss::IndexFlatL2 flat(codebook.Dimension());
  flat.add(codebook.NumWords(), codebook.Words().data());
  std::printf("%8s %10s %10s %10s %12s %9s\n", "features", "assign ms",
              "faiss ms", "agree", "aggregate ms", "total ms");
  for (const int n : counts) {
    const FloatMatrix descriptors = SiftLike(n, &rng);
    const int reps = 20;
    double assign = 0, faiss_assign = 0, aggregate = 0;
    size_t agree = 0;
    std::vector<float> distances(n);
    std::vector<faiss::Index::idx_t> labels(n);
    for (int r = 0; r < reps; ++r) {
      auto start = std::chrono::steady_clock::now();
      const std::vector<int> words = codebook.Assign(descriptors);
      assign += Seconds(start);
      start = std::chrono::steady_clock::now();
      flat.search(n, descriptors.data(), 1, distances.data(), labels.data());
      faiss_assign += Seconds(start);
      agree += std::equal(words.begin(), words.end(), labels.begin(),
                          [](int a, faiss::Index::idx_t b) { return a == b; });
      start = std::chrono::steady_clock::now();
      const Eigen::VectorXf vlad = AggregateVlad(codebook, descriptors, words);
      aggregate += Seconds(start);
      if (vlad.size() == 0) return 1;
    }
    std::printf("%8d %10.3f %10.3f %9d%% %12.3f %9.3f\n", n,
                1e3 * assign / reps, 1e3 * faiss_assign / reps,
                static_cast<int>(100 * agree / reps), 1e3 * aggregate / reps,
                1e3 * (assign + aggregate) / reps);
  }
  return 0;
}
