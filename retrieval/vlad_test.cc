#include "retrieval/vlad.h"

#include <cmath>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

TEST(Vlad, MatchesHandComputedExample) {
  // Two words in 2-D: c0 = (0, 0), c1 = (4, 0).
  FloatMatrix words(2, 2);
  words << 0, 0, 4, 0;
  const Codebook codebook(words);
  // d0 = (1, 0) and d1 = (0, 2) go to c0: residual sum (1, 2).
  // d2 = (5, 0) goes to c1: residual (1, 0).
  FloatMatrix descriptors(3, 2);
  descriptors << 1, 0, 0, 2, 5, 0;
  const Eigen::VectorXf vlad = ComputeVlad(codebook, descriptors);
  ASSERT_EQ(vlad.size(), 4);
  // Intra-normalization: (1, 2) / sqrt(5) and (1, 0); then the global norm
  // of the concatenation is sqrt(2).
  const float s5 = std::sqrt(5.f);
  const float s2 = std::sqrt(2.f);
  EXPECT_NEAR(vlad(0), 1 / s5 / s2, 1e-6);
  EXPECT_NEAR(vlad(1), 2 / s5 / s2, 1e-6);
  EXPECT_NEAR(vlad(2), 1 / s2, 1e-6);
  EXPECT_NEAR(vlad(3), 0, 1e-6);
  EXPECT_NEAR(vlad.norm(), 1, 1e-6);
}

TEST(Vlad, EmptyWordsStayZero) {
  FloatMatrix words(3, 2);
  words << 0, 0, 4, 0, 100, 100;
  FloatMatrix descriptors(2, 2);
  descriptors << 1, 1, 3, 0;
  const Eigen::VectorXf vlad = ComputeVlad(Codebook(words), descriptors);
  EXPECT_EQ(vlad(4), 0);
  EXPECT_EQ(vlad(5), 0);
  EXPECT_NEAR(vlad.norm(), 1, 1e-6);
}

TEST(Vlad, NoDescriptorsGiveTheZeroVector) {
  FloatMatrix words(2, 2);
  words << 0, 0, 4, 0;
  const Eigen::VectorXf vlad = ComputeVlad(Codebook(words), FloatMatrix(0, 2));
  EXPECT_EQ(vlad.size(), 4);
  EXPECT_EQ(vlad.norm(), 0);
}

TEST(Vlad, AggregateRejectsBadWordIds) {
  FloatMatrix words(2, 2);
  words << 0, 0, 4, 0;
  FloatMatrix descriptors(1, 2);
  descriptors << 1, 0;
  EXPECT_THROW(AggregateVlad(Codebook(words), descriptors, {2}),
               std::out_of_range);
  EXPECT_THROW(AggregateVlad(Codebook(words), descriptors, {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
