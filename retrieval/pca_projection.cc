#include "retrieval/pca_projection.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <faiss/VectorTransform.h>

#include "util/logging.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool PcaOptions::Check() const {
  CHECK_OPTION_GE(dim, 0);
  CHECK_OPTION_GE(eigen_power, -1.0);
  CHECK_OPTION_LE(eigen_power, 0.0);
  CHECK_OPTION_GE(max_training_vectors, 2);
  return true;
}

struct PcaProjection::Transform {
  Transform(int d_in, int d_out, float power) : pca(d_in, d_out, power) {}
  faiss::PCAMatrix pca;
};

PcaProjection::PcaProjection() = default;
PcaProjection::~PcaProjection() = default;
PcaProjection::PcaProjection(PcaProjection&&) noexcept = default;
PcaProjection& PcaProjection::operator=(PcaProjection&&) noexcept = default;

PcaProjection PcaProjection::Train(const PcaOptions& options,
                                   const FloatMatrix& sample) {
  if (sample.rows() < 2) {
    throw std::invalid_argument("PCA needs at least 2 training vectors, got " +
                                std::to_string(sample.rows()));
  }
  const int input_dim = static_cast<int>(sample.cols());
  // Directions beyond the sample's rank carry no variance, and whitening
  // amplifies the poorly estimated small ones: whitened outputs are capped at
  // a quarter of the sample size.
  const int n = static_cast<int>(sample.rows());
  const int max_dim = options.eigen_power < 0 ? std::max(1, n / 4) : n - 1;
  const int out_dim = std::min<int>({options.dim, max_dim, input_dim});
  PcaProjection projection;
  projection.transform_ = std::make_unique<Transform>(
      input_dim, out_dim, static_cast<float>(options.eigen_power));
  projection.transform_->pca.train(sample.rows(), sample.data());
  return projection;
}

int PcaProjection::InputDimension() const { return transform_->pca.d_in; }
int PcaProjection::OutputDimension() const { return transform_->pca.d_out; }

FloatMatrix PcaProjection::Apply(const FloatMatrix& vectors) const {
  if (vectors.cols() != InputDimension()) {
    throw std::invalid_argument("PCA input dimension mismatch");
  }
  FloatMatrix out(vectors.rows(), OutputDimension());
  transform_->pca.apply_noalloc(vectors.rows(), vectors.data(), out.data());
  return out;
}

}  // namespace retrieval
}  // namespace colmap_ext
