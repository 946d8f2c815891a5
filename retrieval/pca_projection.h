// PCA (optionally whitening) reduction of global descriptors before indexing
// (Jegou & Chum 2012, "Negative evidences and co-occurrences in image
// retrieval"). The faiss backend stays in the .cc file.
#pragma once

#include <memory>

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

struct PcaOptions {
  // Output dimension; 0 disables the reduction (the paper indexes raw VLAD).
  // (PairRetrieverOptions::pca also takes -1: chosen by survey size.)
  int dim = 0;
  // Eigenvalue power: -0.5 whitens, 0 is a plain projection (the default:
  // whitening learnt from a survey's own <= 2,000 VLADs cost precision on
  // rendered surveys, docs/design.md). Range [-1, 0].
  double eigen_power = 0;
  // Vectors (a seeded random sample of the images) the PCA is learnt from,
  // >= 2. The output dimension is capped at the sample size - 1, and at a
  // quarter of it when whitening.
  int max_training_vectors = 2000;

  [[nodiscard]] bool Check() const;
  bool Enabled() const { return dim > 0; }
};

class PcaProjection {
 public:
  PcaProjection();
  ~PcaProjection();
  PcaProjection(PcaProjection&&) noexcept;
  PcaProjection& operator=(PcaProjection&&) noexcept;

  // Learns the projection from the rows of `sample` (at least 2 rows).
  static PcaProjection Train(const PcaOptions& options,
                             const FloatMatrix& sample);

  int InputDimension() const;
  int OutputDimension() const;

  // Projects each row. Thread-safe.
  FloatMatrix Apply(const FloatMatrix& vectors) const;

 private:
  struct Transform;
  std::unique_ptr<Transform> transform_;
};

}  // namespace retrieval
}  // namespace colmap_ext
