// VLAD global descriptors (paper Sec. III.C.1, Eq. (2); Jegou et al. 2011).
#pragma once

#include "retrieval/codebook.h"
#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

// Eq. (2): v_{k,j} = sum_i a_k(d_i) (d_i(j) - c_k(j)), the residuals of the
// descriptors summed per nearest word; then intra-normalization (each word's
// block to unit L2 norm, empty words stay zero) and a global L2
// normalization. Returns NumWords() * Dimension() values, word-major. An
// image without descriptors gives the zero vector.
Eigen::VectorXf ComputeVlad(const Codebook& codebook,
                            const FloatMatrix& descriptors);

// The same from precomputed nearest-word indices (one per descriptor row).
Eigen::VectorXf AggregateVlad(const Codebook& codebook,
                              const FloatMatrix& descriptors,
                              const std::vector<int>& word_ids);

}  // namespace retrieval
}  // namespace colmap_ext
