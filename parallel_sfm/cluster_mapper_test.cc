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

TEST(ClusterMappingOptions, NumWorkersGivenOrTheCoresUpToEight) {
  ClusterMappingOptions options;
  options.num_workers = 3;
  EXPECT_EQ(options.NumWorkers(), 3);
  options.num_workers = -1;
  EXPECT_GE(options.NumWorkers(), 1);
  EXPECT_LE(options.NumWorkers(), 8);
}

TEST(ScheduledMapperOptions, ColmapKeepsTheGivenOptions) {
  colmap::IncrementalMapperOptions given;
  given.ba_global_images_ratio = 1.3;
  given.ba_local_max_refinements = 4;
  const auto options =
      ScheduledMapperOptions(ClusterBundleSchedule::kColmap, given);
  EXPECT_EQ(options.ba_global_images_ratio, 1.3);
  EXPECT_EQ(options.ba_global_points_ratio, given.ba_global_points_ratio);
  EXPECT_EQ(options.ba_local_max_refinements, 4);
  EXPECT_EQ(options.ba_global_max_refinements, given.ba_global_max_refinements);
}

TEST(ScheduledMapperOptions, LightRunsFewerBundleAdjustments) {
  colmap::IncrementalMapperOptions given;  // COLMAP's defaults
  const auto light = ScheduledMapperOptions(ClusterBundleSchedule::kLight, given);
  EXPECT_EQ(light.ba_global_images_ratio, 3);
  EXPECT_EQ(light.ba_global_points_ratio, 3);
  EXPECT_EQ(light.ba_local_max_refinements, 1);
  EXPECT_EQ(light.ba_global_max_refinements, 1);
  EXPECT_EQ(light.ba_local_function_tolerance, 1e-3);
  EXPECT_EQ(light.ba_global_function_tolerance,
            given.ba_global_function_tolerance);
  EXPECT_TRUE(light.Check());
  // A user's sparser schedule stays.
  given.ba_global_images_ratio = 5;
  const auto sparser = ScheduledMapperOptions(ClusterBundleSchedule::kLight, given);
  EXPECT_EQ(sparser.ba_global_images_ratio, 5);
  EXPECT_EQ(sparser.ba_global_points_ratio, 3);
  // Everything else is the given options'.
  EXPECT_EQ(sparser.ba_local_num_images, given.ba_local_num_images);
  EXPECT_EQ(sparser.min_num_matches, given.min_num_matches);
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
