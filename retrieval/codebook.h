// The visual-word codebook of VLAD (paper Sec. III.B): k words trained by
// Lloyd k-means on a subset of the survey's own descriptors.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

struct CodebookOptions {
  // Number of visual words k (paper: 256).
  int num_words = 256;
  // Lloyd iterations of k-means (faiss default).
  int num_iterations = 25;
  // k-means trains on at most this many descriptors per word; the rest of the
  // training set is subsampled (faiss max_points_per_centroid), > 0.
  int max_points_per_word = 256;
  // Seed of the k-means initialisation.
  int seed = 1;

  [[nodiscard]] bool Check() const;
};

class Codebook {
 public:
  Codebook();
  explicit Codebook(FloatMatrix words);

  // Lloyd k-means (faiss) on `descriptors` (one row each). Throws
  // std::invalid_argument when there are fewer descriptors than words.
  static Codebook Train(const CodebookOptions& options,
                        const FloatMatrix& descriptors);

  // Versioned binary file ("COLMAP_EXT_CODEBOOK", version, k, dim, words).
  // Read throws std::runtime_error naming the problem for a missing, foreign,
  // truncated or newer-version file.
  static Codebook Read(const std::string& path);
  // Writes the file format to `stream`; the caller checks the stream (and
  // writes to a temporary file first: colmap_ext/files/atomic_file.h).
  void Write(std::ostream* stream) const;

  int NumWords() const { return static_cast<int>(words_.rows()); }
  int Dimension() const { return static_cast<int>(words_.cols()); }
  const FloatMatrix& Words() const { return words_; }

  // Index of the nearest word (L2) of each row of `descriptors`: one batched,
  // BLAS-backed exact search. Thread-safe.
  std::vector<int> Assign(const FloatMatrix& descriptors) const;

 private:
  FloatMatrix words_;
  // ||c_k||^2 of every word, for Assign.
  Eigen::VectorXf squared_norms_;
};

}  // namespace retrieval
}  // namespace colmap_ext
