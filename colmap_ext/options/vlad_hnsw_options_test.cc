#include "colmap_ext/options/vlad_hnsw_options.h"

#include <algorithm>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

TEST(VladHnswMatchingOptions, DefaultsAreThePapers) {
  const VladHnswMatchingOptions options;
  EXPECT_TRUE(options.Check());
  const auto& r = options.retrieval;
  EXPECT_EQ(r.codebook.num_words, 256);
  EXPECT_DOUBLE_EQ(r.codebook_image_fraction, 0.2);
  EXPECT_EQ(r.codebook_features_per_image, 1500);
  EXPECT_EQ(r.max_num_features, 8192);
  EXPECT_EQ(r.index.hnsw_m, 32);
  EXPECT_EQ(r.selection.num_neighbors, 300);
  EXPECT_EQ(options.selection, "adaptive");
  EXPECT_EQ(options.index_type, "auto");
  EXPECT_EQ(r.index.type, retrieval::IndexType::kAuto);
  EXPECT_EQ(r.pca.dim, -1);
  EXPECT_DOUBLE_EQ(r.pca.eigen_power, 0);
  EXPECT_EQ(r.priors.veto_spacings, 30);
  EXPECT_EQ(r.auto_max_raw_images, 2000);
  EXPECT_EQ(r.auto_max_exact_images, 100000);
  EXPECT_EQ(r.selection.fixed_num_neighbors, 30);
  EXPECT_EQ(options.expansion_rounds, 2);  // the paper stops at retrieval (0)
}

TEST(VladHnswMatchingOptions, RetrievalOnlyNeedsAMatchList) {
  VladHnswMatchingOptions options;
  options.retrieval_only = true;
  EXPECT_FALSE(options.Check());
  options.match_list_path = "pairs.txt";
  EXPECT_TRUE(options.Check());
}

TEST(VladHnswMatchingOptions, RegisteredUnderTheSectionName) {
  const std::string ini = testing::TempDir() + "/vlad_options.ini";
  std::ofstream(ini) << "database_path=db.db\n"
                        "[VladHnswMatching]\nnum_words=64\nhnsw_m=16\n"
                        "selection=fixed\nfixed_num_neighbors=12\n"
                        "index_type=hnsw\npca_dim=0\n";
  colmap::OptionManager manager;
  VladHnswMatchingOptions options;
  manager.AddDatabaseOptions();
  AddVladHnswMatchingOptions(&manager, &options);
  ASSERT_TRUE(manager.Read(ini));
  ASSERT_TRUE(ParseModes(&options));
  EXPECT_EQ(options.retrieval.codebook.num_words, 64);
  EXPECT_EQ(options.retrieval.index.hnsw_m, 16);
  EXPECT_EQ(options.retrieval.selection.mode, retrieval::SelectionMode::kFixed);
  EXPECT_EQ(options.retrieval.selection.fixed_num_neighbors, 12);
  EXPECT_EQ(options.retrieval.index.type, retrieval::IndexType::kHnsw);
  EXPECT_EQ(options.retrieval.pca.dim, 0);
}

// One field per setting: the seed and the PCA dimension are the library's
// own fields, and each mode text sets exactly its enum.
TEST(VladHnswMatchingOptions, ModesParseOnceAndNameTheAllowedValues) {
  colmap::OptionManager manager;
  VladHnswMatchingOptions options;
  AddVladHnswMatchingOptions(&manager, &options);
  const char* argv[] = {"colmap", "--VladHnswMatching.seed", "7",
                        "--VladHnswMatching.index_type", "exact"};
  manager.Parse(5, const_cast<char**>(argv));
  ASSERT_TRUE(ParseModes(&options));
  EXPECT_EQ(options.retrieval.codebook.seed, 7);
  EXPECT_EQ(options.retrieval.index.type, retrieval::IndexType::kExact);
  EXPECT_EQ(options.retrieval.selection.mode, retrieval::SelectionMode::kAdaptive);
  for (const char* bad : {"ivf", "HNSW", ""}) {
    options.index_type = bad;
    ::testing::internal::CaptureStderr();
    EXPECT_FALSE(ParseModes(&options)) << bad;
    EXPECT_NE(::testing::internal::GetCapturedStderr().find(
                  "is not one of: auto, hnsw, exact"),
              std::string::npos);
  }
  options.index_type = "hnsw";
  options.selection = "top";
  ::testing::internal::CaptureStderr();
  EXPECT_FALSE(ParseModes(&options));
  EXPECT_NE(::testing::internal::GetCapturedStderr().find(
                "--VladHnswMatching.selection 'top' is not one of: adaptive, fixed"),
            std::string::npos);
  options.selection = "fixed";
  EXPECT_EQ(options.retrieval.priors.use, retrieval::PriorUse::kAuto);
  options.use_priors = "off";
  ASSERT_TRUE(ParseModes(&options));
  EXPECT_EQ(options.retrieval.priors.use, retrieval::PriorUse::kOff);
  options.use_priors = "yes";
  ::testing::internal::CaptureStderr();
  EXPECT_FALSE(ParseModes(&options));
  EXPECT_NE(::testing::internal::GetCapturedStderr().find(
                "--VladHnswMatching.use_priors 'yes' is not one of: auto, on, off"),
            std::string::npos);
}

TEST(VladHnswMatchingOptions, PriorOptionsAreRegisteredAndChecked) {
  colmap::OptionManager manager;
  VladHnswMatchingOptions options;
  AddVladHnswMatchingOptions(&manager, &options);
  const char* argv[] = {"colmap", "--VladHnswMatching.use_priors", "on",
                        "--VladHnswMatching.prior_is_gps", "0"};
  manager.Parse(5, const_cast<char**>(argv));
  ASSERT_TRUE(ParseModes(&options));
  EXPECT_EQ(options.retrieval.priors.use, retrieval::PriorUse::kOn);
  EXPECT_FALSE(options.prior_is_gps);
  EXPECT_TRUE(options.Check());
  options.retrieval.priors.veto_spacings = 1;  // inside the near reach
  EXPECT_FALSE(options.Check());
}

// Half of the 56 options of before (issue 40): only those a row of the
// survey matrix, a run's files or the paper need; the rest are constants.
TEST(VladHnswMatchingOptions, AtMost28AreRegistered) {
  colmap::OptionManager manager;
  OptionRegistry registry(&manager);
  VladHnswMatchingOptions options;
  AddVladHnswMatchingOptions(&registry, &options);
  const std::string text = registry.ValuesText();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 28) << text;
  for (const char* gone : {"prior_gate", "prior_gate_spacings", "query_expansion",
                           "transitive_iterations", "num_threads"}) {
    EXPECT_EQ(text.find(std::string("VladHnswMatching.") + gone + "="),
              std::string::npos)
        << gone;
  }
}

TEST(VladHnswMatchingOptions, CommandLineOutOfRangeFailsCheck) {
  colmap::OptionManager manager;
  VladHnswMatchingOptions options;
  AddVladHnswMatchingOptions(&manager, &options);
  const char* argv[] = {"colmap", "--VladHnswMatching.std_multiplier", "-2"};
  manager.Parse(3, const_cast<char**>(argv));
  EXPECT_FALSE(options.Check());
}

TEST(VladHnswMatchingOptions, ExpansionRanges) {
  VladHnswMatchingOptions options;
  options.expansion_rounds = -1;
  EXPECT_FALSE(options.Check());
  options.expansion_rounds = 2;
  EXPECT_TRUE(options.Check());
  options.retrieval_only = true;
  options.match_list_path = "pairs.txt";
  EXPECT_TRUE(options.Check());  // the rounds are not run (they need matching)
  options.retrieval_only = false;
  options.expansion.max_pairs_per_image = 0;
  EXPECT_FALSE(options.Check());
  options.expansion.max_pairs_per_image = 8;
  options.expansion.min_chained_matches = -1;
  EXPECT_FALSE(options.Check());
  options.expansion.min_chained_matches = 0;  // the triangles alone
  EXPECT_TRUE(options.Check());
}

TEST(VladHnswMatchingOptions, PretestAndTopUpAreRegisteredAndChecked) {
  colmap::OptionManager manager;
  VladHnswMatchingOptions options;
  AddVladHnswMatchingOptions(&manager, &options);
  EXPECT_EQ(options.matching.pretest.num_features, 2000);
  EXPECT_EQ(options.matching.pretest.min_num_inliers, 7);
  EXPECT_TRUE(options.pretest_retrieved);
  EXPECT_EQ(options.topup.min_partners, 8);
  EXPECT_EQ(options.topup.num_neighbors, 30);
  EXPECT_EQ(options.topup.partner_ratio, 0.75);
  const char* argv[] = {"colmap",
                        "--VladHnswMatching.pretest_num_features", "500",
                        "--VladHnswMatching.pretest_retrieved", "0",
                        "--VladHnswMatching.topup_min_partners", "0"};
  manager.Parse(7, const_cast<char**>(argv));
  EXPECT_EQ(options.matching.pretest.num_features, 500);
  EXPECT_FALSE(options.pretest_retrieved);
  EXPECT_EQ(options.topup.min_partners, 0);  // no top-up
  EXPECT_TRUE(options.Check());
  options.matching.pretest.min_num_inliers = 3;  // below a homography's sample
  EXPECT_FALSE(options.Check());
  options.matching.pretest.min_num_inliers = 7;
  options.matching.pretest.num_features = 0;
  EXPECT_FALSE(options.Check());
  options.matching.pretest.num_features = 2000;
  options.topup.min_partners = -1;
  EXPECT_FALSE(options.Check());
  options.topup.min_partners = 8;
  options.topup.num_neighbors = 0;
  EXPECT_FALSE(options.Check());
  options.topup.num_neighbors = 30;
  options.topup.partner_ratio = 1.5;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace colmap_ext
