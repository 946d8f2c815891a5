#include "retrieval/pca_projection.h"

#include <random>

#include <faiss/VectorTransform.h>
#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

TEST(PcaProjection, WhitenedOutputHasUnitVariance) {
  // Data on a 3-D subspace of a 20-D space with very unequal variances.
  std::mt19937 rng(1);
  std::normal_distribution<float> normal;
  FloatMatrix data(2000, 20);
  for (int i = 0; i < data.rows(); ++i) {
    const float a = 10 * normal(rng), b = 3 * normal(rng), c = normal(rng);
    for (int j = 0; j < 20; ++j) {
      data(i, j) = a * (j % 2) + b * (j % 3 == 0) + c * (j < 5);
    }
  }
  const auto variances = [&data](double power) {
    PcaOptions options;
    options.dim = 3;
    options.eigen_power = power;
    const PcaProjection pca = PcaProjection::Train(options, data);
    EXPECT_EQ(pca.OutputDimension(), 3);
    const FloatMatrix out = pca.Apply(data);
    std::vector<double> v;
    for (int j = 0; j < 3; ++j) {
      const Eigen::VectorXf col = out.col(j);
      v.push_back((col.array() - col.mean()).square().mean());
    }
    return v;
  };
  // Whitening equalises the component variances; a plain projection keeps
  // them unequal, largest first.
  const std::vector<double> white = variances(-0.5);
  EXPECT_NEAR(white[1] / white[0], 1.0, 0.01);
  EXPECT_NEAR(white[2] / white[0], 1.0, 0.01);
  const std::vector<double> plain = variances(0);
  EXPECT_GT(plain[0], 4 * plain[2]);
}

TEST(PcaProjection, FewerVectorsThanDimensionsMatchesFaiss) {
  // The leading-components path (n < dimension, as for VLADs) must learn
  // what faiss's full PCAMatrix::train learns: the same outputs up to the
  // sign of each component.
  std::mt19937 rng(2);
  std::normal_distribution<float> normal;
  const int n = 300, dim = 1000, out_dim = 40;
  FloatMatrix basis(60, dim);
  for (Eigen::Index i = 0; i < basis.size(); ++i) basis.data()[i] = normal(rng);
  FloatMatrix data(n, dim);
  for (int i = 0; i < n; ++i) {
    data.row(i).setConstant(0.5f);
    for (int b = 0; b < basis.rows(); ++b) {
      data.row(i) += (normal(rng) * 10.0f / (b + 1)) * basis.row(b);
    }
  }
  for (const double power : {-0.5, 0.0}) {
    PcaOptions options;
    options.dim = out_dim;
    options.eigen_power = power;
    options.max_training_vectors = n;
    const FloatMatrix ours = PcaProjection::Train(options, data).Apply(data);
    faiss::PCAMatrix reference(dim, out_dim, static_cast<float>(power));
    reference.train(n, data.data());
    FloatMatrix expected(n, out_dim);
    reference.apply_noalloc(n, data.data(), expected.data());
    ASSERT_EQ(ours.cols(), out_dim);
    for (int j = 0; j < out_dim; ++j) {
      const float sign = ours.col(j).dot(expected.col(j)) < 0 ? -1.0f : 1.0f;
      const float scale = expected.col(j).cwiseAbs().maxCoeff();
      EXPECT_LT((sign * ours.col(j) - expected.col(j)).cwiseAbs().maxCoeff(),
                1e-3f * scale)
          << "component " << j << ", eigen power " << power;
    }
  }
}

TEST(PcaProjection, DimensionIsCappedByTheSample) {
  FloatMatrix data = FloatMatrix::Random(10, 50);
  PcaOptions options;
  options.dim = 256;
  options.eigen_power = 0;
  EXPECT_EQ(PcaProjection::Train(options, data).OutputDimension(), 9);
  options.eigen_power = -0.5;
  EXPECT_EQ(PcaProjection::Train(options, data).OutputDimension(), 2);
  EXPECT_THROW(PcaProjection::Train(options, FloatMatrix::Random(1, 50)),
               std::invalid_argument);
}

TEST(PcaOptions, Check) {
  PcaOptions options;
  EXPECT_TRUE(options.Check());
  options.eigen_power = 0.5;
  EXPECT_FALSE(options.Check());
  options = PcaOptions();
  options.dim = -1;
  EXPECT_FALSE(options.Check());
  options = PcaOptions();
  options.max_training_vectors = 1;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
