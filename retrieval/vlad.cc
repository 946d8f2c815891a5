#include "retrieval/vlad.h"

#include <stdexcept>
#include <string>

namespace colmap_ext {
namespace retrieval {

Eigen::VectorXf AggregateVlad(const Codebook& codebook,
                              const FloatMatrix& descriptors,
                              const std::vector<int>& word_ids) {
  const int num_words = codebook.NumWords();
  const int dim = codebook.Dimension();
  if (static_cast<size_t>(descriptors.rows()) != word_ids.size()) {
    throw std::invalid_argument("one word id per descriptor expected");
  }
  Eigen::VectorXf vlad = Eigen::VectorXf::Zero(num_words * dim);
  Eigen::Map<FloatMatrix> vlad_blocks(vlad.data(), num_words, dim);
  const FloatMatrix& words = codebook.Words();
  for (Eigen::Index i = 0; i < descriptors.rows(); ++i) {
    const int k = word_ids[i];
    if (k < 0 || k >= num_words) {
      throw std::out_of_range("word id " + std::to_string(k) +
                              " outside the codebook");
    }
    vlad_blocks.row(k) += descriptors.row(i) - words.row(k);
  }
  // Intra-normalization suppresses bursty words (Arandjelovic & Zisserman).
  for (int k = 0; k < num_words; ++k) {
    const float norm = vlad_blocks.row(k).norm();
    if (norm > 0) {
      vlad_blocks.row(k) /= norm;
    }
  }
  const float norm = vlad.norm();
  if (norm > 0) {
    vlad /= norm;
  }
  return vlad;
}

Eigen::VectorXf ComputeVlad(const Codebook& codebook,
                            const FloatMatrix& descriptors) {
  if (descriptors.rows() == 0) {
    return Eigen::VectorXf::Zero(codebook.NumWords() * codebook.Dimension());
  }
  return AggregateVlad(codebook, descriptors, codebook.Assign(descriptors));
}

}  // namespace retrieval
}  // namespace colmap_ext
