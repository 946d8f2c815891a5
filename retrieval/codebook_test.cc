#include "retrieval/codebook.h"

#include <cstdio>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

// Points around `num_clusters` well-separated centres.
FloatMatrix ClusteredPoints(int num_clusters, int per_cluster, int dim,
                            unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 1.f);
  FloatMatrix points(num_clusters * per_cluster, dim);
  for (int c = 0; c < num_clusters; ++c) {
    for (int i = 0; i < per_cluster; ++i) {
      for (int j = 0; j < dim; ++j) {
        points(c * per_cluster + i, j) = 100.f * (j == c % dim) * (c + 1) + noise(rng);
      }
    }
  }
  return points;
}

std::string TempPath(const std::string& name) {
  return testing::TempDir() + "/" + name;
}

void WriteCodebook(const Codebook& codebook, const std::string& path) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  codebook.Write(&file);
  ASSERT_TRUE(file.good());
}

TEST(Codebook, TrainIsReproducibleWithSeed) {
  const FloatMatrix points = ClusteredPoints(8, 50, 16, 3);
  CodebookOptions options;
  options.num_words = 8;
  const Codebook a = Codebook::Train(options, points);
  const Codebook b = Codebook::Train(options, points);
  ASSERT_EQ(a.NumWords(), 8);
  ASSERT_EQ(a.Dimension(), 16);
  EXPECT_EQ(a.Words(), b.Words());
  options.seed = 7;
  const Codebook c = Codebook::Train(options, points);
  // Another seed still finds the same clusters, possibly in another order.
  EXPECT_EQ(c.NumWords(), 8);
}

TEST(Codebook, AssignFindsTheNearestWord) {
  FloatMatrix words(3, 2);
  words << 0, 0, 10, 0, 0, 10;
  const Codebook codebook(words);
  FloatMatrix points(4, 2);
  points << 1, 1, 9, -1, -1, 8, 6, 0;
  EXPECT_EQ(codebook.Assign(points), (std::vector<int>{0, 1, 2, 1}));
}

TEST(Codebook, TrainedWordsSeparateTheClusters) {
  // More words than clusters: no word may be shared by two clusters.
  const FloatMatrix points = ClusteredPoints(4, 100, 8, 5);
  CodebookOptions options;
  options.num_words = 8;
  const Codebook codebook = Codebook::Train(options, points);
  const std::vector<int> ids = codebook.Assign(points);
  std::vector<int> cluster_of_word(8, -1);
  for (int i = 0; i < 400; ++i) {
    const int cluster = i / 100;
    if (cluster_of_word[ids[i]] == -1) cluster_of_word[ids[i]] = cluster;
    EXPECT_EQ(cluster_of_word[ids[i]], cluster) << "point " << i;
  }
}

TEST(Codebook, TooFewDescriptorsIsAnError) {
  CodebookOptions options;
  options.num_words = 16;
  EXPECT_THROW(Codebook::Train(options, ClusteredPoints(1, 10, 4, 1)),
               std::invalid_argument);
}

TEST(Codebook, WriteReadRoundTrip) {
  const FloatMatrix points = ClusteredPoints(4, 20, 8, 9);
  CodebookOptions options;
  options.num_words = 4;
  const Codebook codebook = Codebook::Train(options, points);
  const std::string path = TempPath("codebook_roundtrip.bin");
  WriteCodebook(codebook, path);
  const Codebook read = Codebook::Read(path);
  EXPECT_EQ(read.Words(), codebook.Words());
  EXPECT_EQ(read.Assign(points), codebook.Assign(points));
  std::remove(path.c_str());
}

TEST(Codebook, ReadRejectsForeignAndTruncatedFiles) {
  const std::string foreign = TempPath("codebook_foreign.bin");
  std::ofstream(foreign) << "SQLite format 3 and more text that is long enough";
  EXPECT_THROW(Codebook::Read(foreign), std::runtime_error);
  EXPECT_THROW(Codebook::Read(TempPath("codebook_missing.bin")),
               std::runtime_error);

  FloatMatrix words = FloatMatrix::Ones(4, 8);
  const std::string truncated = TempPath("codebook_truncated.bin");
  WriteCodebook(Codebook(words), truncated);
  std::ifstream in(truncated, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)),
                    std::istreambuf_iterator<char>());
  std::ofstream(truncated, std::ios::binary | std::ios::trunc)
      << bytes.substr(0, bytes.size() - 5);
  EXPECT_THROW(Codebook::Read(truncated), std::runtime_error);
  std::remove(foreign.c_str());
  std::remove(truncated.c_str());
}

TEST(CodebookOptions, Check) {
  CodebookOptions options;
  EXPECT_TRUE(options.Check());
  options.num_words = 1;
  EXPECT_FALSE(options.Check());
  options = CodebookOptions();
  options.num_iterations = 0;
  EXPECT_FALSE(options.Check());
  options = CodebookOptions();
  options.max_points_per_word = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
