#include "colmap_ext/options/parallel_mapper_options.h"

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

ParallelMapperCommandOptions Valid() {
  ParallelMapperCommandOptions options;
  options.output_path = "sparse";
  return options;
}

TEST(ParallelMapperCommandOptions, StageIsOneOfTheKnownModes) {
  for (const char* stage : {"all", "partition", "merge"}) {
    ParallelMapperCommandOptions options = Valid();
    options.stage = stage;
    EXPECT_TRUE(options.Check()) << stage;
  }
  ParallelMapperCommandOptions options = Valid();
  options.stage = "clusters";
  EXPECT_FALSE(options.Check());
  options.stage = "";
  EXPECT_FALSE(options.Check());
}

TEST(ParallelMapperCommandOptions, ClusterStageNeedsAnIndex) {
  ParallelMapperCommandOptions options = Valid();
  options.stage = "cluster";
  EXPECT_FALSE(options.Check());
  options.cluster_index = 0;
  EXPECT_TRUE(options.Check());
}

TEST(ParallelMapperCommandOptions, LockTimeoutIsNotNegative) {
  ParallelMapperCommandOptions options = Valid();
  options.lock_timeout = -1;
  EXPECT_FALSE(options.Check());
}

// ParseModes fails and says `message` on stderr.
void ExpectModesRejected(ParallelMapperCommandOptions* options,
                         const std::string& message) {
  ::testing::internal::CaptureStderr();
  EXPECT_FALSE(ParseModes(options));
  EXPECT_NE(::testing::internal::GetCapturedStderr().find(message),
            std::string::npos)
      << message;
}

TEST(ParallelMapperCommandOptions, PartitionMethodParsesOnce) {
  ParallelMapperCommandOptions options = Valid();
  EXPECT_EQ(options.mapper.partition.method,
            parallel_sfm::PartitionMethod::kSpectral);
  options.partition_method = "metis";
  ASSERT_TRUE(ParseModes(&options));
  EXPECT_EQ(options.mapper.partition.method,
            parallel_sfm::PartitionMethod::kMetis);
  options.partition_method = "kmeans";
  ExpectModesRejected(&options,
                      "--ParallelMapping.partition_method 'kmeans' is not one "
                      "of: spectral, metis");
}

TEST(ParallelMapperCommandOptions, ClusterBaScheduleParsesOnce) {
  ParallelMapperCommandOptions options = Valid();
  ASSERT_TRUE(ParseModes(&options));
  EXPECT_EQ(options.mapper.mapping.ba_schedule,
            parallel_sfm::ClusterBundleSchedule::kLight);
  options.cluster_ba_schedule = "colmap";
  ASSERT_TRUE(ParseModes(&options));
  EXPECT_EQ(options.mapper.mapping.ba_schedule,
            parallel_sfm::ClusterBundleSchedule::kColmap);
  options.cluster_ba_schedule = "fast";
  ExpectModesRejected(&options,
                      "--ParallelMapping.cluster_ba_schedule 'fast' is not one "
                      "of: light, colmap");
}

// The workspace fingerprint holds the options that shape the partition and
// the cluster models, and none of those of later stages or of the run.
TEST(ParallelMapperCommandOptions, StoredResultsAreThePartitionAndClusters) {
  colmap::OptionManager manager;
  OptionRegistry registry(&manager);
  ParallelMapperCommandOptions options = Valid();
  AddParallelMapperOptions(&registry, &options);
  const std::string stored = registry.StoredResultsText();
  for (const char* name :
       {"min_num_inliers", "inlier_weight_ratio", "max_cluster_size",
        "image_overlap", "partition_method", "init_num_trials",
        "cluster_ba_schedule"}) {
    EXPECT_NE(stored.find(std::string("ParallelMapping.") + name + "="),
              std::string::npos)
        << name;
  }
  for (const char* name :
       {"output_path", "overwrite", "stage", "cluster_index", "workspace_path",
        "lock_timeout", "num_workers", "merge_", "global_ba", "ba_cauchy",
        "ba_function", "tie_", "write_report", "report_path"}) {
    EXPECT_EQ(stored.find(name), std::string::npos) << name;
  }
  // Every option is in one of the two sets, in ValuesText.
  const std::string all = registry.ValuesText();
  EXPECT_NE(all.find("ParallelMapping.tie_grid_size="), std::string::npos);
  EXPECT_NE(all.find("output_path=sparse"), std::string::npos);
}

}  // namespace
}  // namespace colmap_ext
