#include "retrieval/codebook.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <faiss/Clustering.h>
#include <faiss/IndexFlat.h>

#include "retrieval/blas.h"
#include "util/logging.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;
namespace {

constexpr char kMagic[] = "COLMAP_EXT_CODEBOOK";
constexpr uint32_t kVersion = 1;

}  // namespace

bool CodebookOptions::Check() const {
  CHECK_OPTION_GT(num_words, 1);
  CHECK_OPTION_GT(num_iterations, 0);
  CHECK_OPTION_GT(max_points_per_word, 0);
  return true;
}

Codebook::Codebook() = default;

Codebook::Codebook(FloatMatrix words)
    : words_(std::move(words)),
      squared_norms_(words_.rowwise().squaredNorm()) {}

Codebook Codebook::Train(const CodebookOptions& options,
                         const FloatMatrix& descriptors) {
  if (descriptors.rows() < options.num_words) {
    throw std::invalid_argument(
        "codebook training needs at least as many descriptors as words (" +
        std::to_string(descriptors.rows()) + " descriptors for " +
        std::to_string(options.num_words) +
        " words); use more images (codebook_image_fraction), more features "
        "per image (codebook_features_per_image) or fewer words (num_words)");
  }
  faiss::ClusteringParameters params;
  params.niter = options.num_iterations;
  params.seed = options.seed;
  params.max_points_per_centroid = options.max_points_per_word;
  params.verbose = false;
  const int dim = static_cast<int>(descriptors.cols());
  faiss::Clustering clustering(dim, options.num_words, params);
  faiss::IndexFlatL2 assigner(dim);
  clustering.train(descriptors.rows(), descriptors.data(), assigner);
  FloatMatrix words(options.num_words, dim);
  std::memcpy(words.data(), clustering.centroids.data(),
              sizeof(float) * words.size());
  return Codebook(std::move(words));
}

Codebook Codebook::Read(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    throw std::runtime_error("cannot open codebook file " + path);
  }
  char magic[sizeof(kMagic)] = {};
  uint32_t version = 0;
  int32_t num_words = 0;
  int32_t dim = 0;
  file.read(magic, sizeof(kMagic));
  file.read(reinterpret_cast<char*>(&version), sizeof(version));
  file.read(reinterpret_cast<char*>(&num_words), sizeof(num_words));
  file.read(reinterpret_cast<char*>(&dim), sizeof(dim));
  if (!file || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
    throw std::runtime_error(path +
                             " is not a colmap_ext codebook file (an existing "
                             "codebook_path is read as one); pass another "
                             "--VladHnswMatching.codebook_path: a codebook this "
                             "command wrote, or a new file to train one into");
  }
  if (version != kVersion) {
    throw std::runtime_error(
        path + " is a codebook of format version " + std::to_string(version) +
        ", this build reads version " + std::to_string(kVersion) +
        "; retrain it by passing a new --VladHnswMatching.codebook_path");
  }
  if (num_words <= 0 || dim <= 0) {
    throw std::runtime_error(path + " has an empty or corrupt codebook header");
  }
  FloatMatrix words(num_words, dim);
  file.read(reinterpret_cast<char*>(words.data()),
            sizeof(float) * words.size());
  if (!file) {
    throw std::runtime_error(path + " is truncated: expected " +
                             std::to_string(num_words) + " words of dimension " +
                             std::to_string(dim));
  }
  return Codebook(std::move(words));
}

void Codebook::Write(std::ostream* stream) const {
  const uint32_t version = kVersion;
  const int32_t num_words = NumWords();
  const int32_t dim = Dimension();
  stream->write(kMagic, sizeof(kMagic));
  stream->write(reinterpret_cast<const char*>(&version), sizeof(version));
  stream->write(reinterpret_cast<const char*>(&num_words), sizeof(num_words));
  stream->write(reinterpret_cast<const char*>(&dim), sizeof(dim));
  stream->write(reinterpret_cast<const char*>(words_.data()),
                sizeof(float) * words_.size());
}

std::vector<int> Codebook::Assign(const FloatMatrix& descriptors) const {
  if (words_.rows() == 0) {
    throw std::logic_error("Codebook::Assign on an empty codebook");
  }
  if (descriptors.cols() != Dimension()) {
    throw std::invalid_argument(
        "descriptor dimension " + std::to_string(descriptors.cols()) +
        " does not match the codebook's " + std::to_string(Dimension()));
  }
  // argmin_k ||x - c_k||^2 = argmin_k ||c_k||^2 - 2 x.c_k: one BLAS sgemm
  // per block of descriptors, then a row-wise argmin. faiss's IndexFlatL2
  // does the same sgemm plus its general k-NN result handling, which costs
  // 10-15 % more at k = 1 (retrieval/vlad_bench, 8,192 descriptors, one
  // core: 7.2-7.5 ms here, 8.3-8.6 ms through faiss, same labels); this is
  // the hot loop of retrieval.
  const int num_words = NumWords();
  const int dim = Dimension();
  const Eigen::Index n = descriptors.rows();
  std::vector<int> labels(n);
  constexpr Eigen::Index kBlock = 1024;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic> scores(num_words, kBlock);
  for (Eigen::Index begin = 0; begin < n; begin += kBlock) {
    const int rows = static_cast<int>(std::min(kBlock, n - begin));
    // Column-major scores (words x rows) = -2 * words * block^T; both
    // row-major operands are their transposes in column-major terms.
    const char trans_a = 'T', trans_b = 'N';
    const float alpha = -2, beta = 0;
    sgemm_(&trans_a, &trans_b, &num_words, &rows, &dim, &alpha, words_.data(),
           &dim, descriptors.data() + begin * dim, &dim, &beta, scores.data(),
           &num_words);
    const float* norms = squared_norms_.data();
    for (int i = 0; i < rows; ++i) {
      const float* column = scores.data() + static_cast<Eigen::Index>(i) * num_words;
      int best = 0;
      float best_score = column[0] + norms[0];
      for (int k = 1; k < num_words; ++k) {
        const float score = column[k] + norms[k];
        if (score < best_score) {
          best_score = score;
          best = k;
        }
      }
      labels[begin + i] = best;
    }
  }
  return labels;
}

}  // namespace retrieval
}  // namespace colmap_ext
