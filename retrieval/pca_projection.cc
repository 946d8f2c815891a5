#include "retrieval/pca_projection.h"

#include <algorithm>
#include <vector>
#include <stdexcept>
#include <string>

#include <faiss/VectorTransform.h>

#include "retrieval/blas.h"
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

namespace {

// The same model as faiss::PCAMatrix::train on fewer vectors than
// dimensions (eigenvectors of the centred Gram matrix, mapped back to the
// input space and normalised), but only the d_out leading components are
// computed (LAPACK dsyevr) where faiss decomposes and maps back all n
// (dsyev): 2,000 VLADs of 32,768 dimensions took 10.6 s of a 49 s retrieval
// of 5,000 images through faiss. faiss then applies it as usual.
void TrainLeadingComponents(const FloatMatrix& sample, faiss::PCAMatrix* pca) {
  const int n = static_cast<int>(sample.rows());
  const int d_in = static_cast<int>(sample.cols());
  const int d_out = pca->d_out;
  const Eigen::RowVectorXf mean = sample.colwise().mean();
  const FloatMatrix centred = sample.rowwise() - mean;
  // Row-major centred (n x d_in) is the column-major X (d_in x n):
  // gram = X^T X, upper triangle.
  std::vector<float> gram(static_cast<size_t>(n) * n);
  const float one = 1, zero = 0;
  ssyrk_("U", "T", &n, &d_in, &one, centred.data(), &d_in, &zero, gram.data(), &n);
  std::vector<double> gram_d(gram.begin(), gram.end());
  // The d_out largest eigenpairs (dsyevr returns them in ascending order).
  const int il = n - d_out + 1, iu = n;
  const double unused = 0, abstol = 0;
  int found = 0, info = 0, lwork = -1, liwork = -1, iwork_size = 0;
  double work_size = 0;
  std::vector<double> values(n), vectors(static_cast<size_t>(n) * d_out);
  std::vector<int> support(2 * static_cast<size_t>(d_out));
  dsyevr_("V", "I", "U", &n, gram_d.data(), &n, &unused, &unused, &il, &iu,
          &abstol, &found, values.data(), vectors.data(), &n, support.data(),
          &work_size, &lwork, &iwork_size, &liwork, &info);
  lwork = static_cast<int>(work_size);
  liwork = iwork_size;
  std::vector<double> work(lwork);
  std::vector<int> iwork(liwork);
  dsyevr_("V", "I", "U", &n, gram_d.data(), &n, &unused, &unused, &il, &iu,
          &abstol, &found, values.data(), vectors.data(), &n, support.data(),
          work.data(), &lwork, iwork.data(), &liwork, &info);
  if (info != 0 || found != d_out) {
    throw std::runtime_error("the PCA eigen-decomposition failed (LAPACK dsyevr "
                             "info " + std::to_string(info) + ")");
  }
  // Descending order, as faiss keeps them.
  std::vector<float> leading(static_cast<size_t>(n) * d_out);
  pca->eigenvalues.assign(d_in, 0);
  for (int i = 0; i < d_out; ++i) {
    const int from = d_out - 1 - i;
    pca->eigenvalues[i] = static_cast<float>(values[from]);
    std::copy(vectors.begin() + static_cast<size_t>(from) * n,
              vectors.begin() + static_cast<size_t>(from + 1) * n,
              leading.begin() + static_cast<size_t>(i) * n);
  }
  // Components in the input space: X * v, one column of d_in each.
  pca->PCAMat.assign(static_cast<size_t>(d_in) * d_out, 0);
  sgemm_("N", "N", &d_in, &d_out, &n, &one, centred.data(), &d_in,
         leading.data(), &n, &zero, pca->PCAMat.data(), &d_in);
  Eigen::Map<Eigen::MatrixXf> components(pca->PCAMat.data(), d_in, d_out);
  components.colwise().normalize();
  pca->mean.assign(mean.data(), mean.data() + d_in);
  pca->prepare_Ab();
  pca->is_trained = true;
}

}  // namespace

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
  faiss::PCAMatrix& pca = projection.transform_->pca;
  if (n < input_dim) {
    TrainLeadingComponents(sample, &pca);
  } else {
    pca.train(sample.rows(), sample.data());
  }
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
