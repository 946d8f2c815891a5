#include "colmap_ext/options/option_registry.h"

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

TEST(OptionRegistry, RecordsValuesAsParsedAndAsIniSections) {
  colmap::OptionManager manager;
  OptionRegistry registry(&manager);
  std::string output = "sparse";
  int size = 500;
  double timeout = 60;
  registry.AddDefaultOption("output_path", &output, "folder");
  registry.AddDefaultOption("ParallelMapping.max_cluster_size", &size, "size");
  registry.AddDefaultOption("ParallelMapping.lock_timeout", &timeout, "wait",
                            OptionScope::kLaterStages);
  size = 12;  // what parsing "--ParallelMapping.max_cluster_size 12" does
  EXPECT_EQ(registry.ValuesText(),
            "output_path=sparse\nParallelMapping.max_cluster_size=12\n"
            "ParallelMapping.lock_timeout=60\n");
  EXPECT_EQ(registry.StoredResultsText(),
            "output_path=sparse\nParallelMapping.max_cluster_size=12\n");
  EXPECT_EQ(registry.IniSections(),
            "[ParallelMapping]\nmax_cluster_size=12\nlock_timeout=60\n");
}

}  // namespace
}  // namespace colmap_ext
