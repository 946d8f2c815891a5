#include "colmap_ext/parallel_mapper_options.h"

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

}  // namespace
}  // namespace colmap_ext
