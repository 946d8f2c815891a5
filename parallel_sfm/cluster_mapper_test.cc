#include "parallel_sfm/cluster_mapper.h"

#include <gtest/gtest.h>

namespace colmap_ext {
namespace parallel_sfm {
namespace {

TEST(LargestFirst, LargestClusterStartsFirstTiesKeepIndexOrder) {
  EXPECT_EQ(LargestFirst({3, 9, 3, 12, 9}), (std::vector<int>{3, 1, 4, 0, 2}));
  EXPECT_TRUE(LargestFirst({}).empty());
}

TEST(ClusterMappingOptions, RejectsNoInitialisationTrials) {
  ClusterMappingOptions options;
  EXPECT_TRUE(options.Check());
  options.init_num_trials = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
