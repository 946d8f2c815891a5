#include "colmap_ext/matching/pair_matching.h"

#include <gtest/gtest.h>

#include "colmap_ext/database/test_databases.h"

namespace colmap_ext {
namespace {

// Each test with our exact matcher and with COLMAP's.
class PairMatcherTest : public ::testing::TestWithParam<DescriptorMatcherType> {
 protected:
  BlockMatcherOptions Kind() const {
    BlockMatcherOptions options;
    options.type = GetParam();
    return options;
  }
  std::string Name(const std::string& name) const {
    return name + (GetParam() == DescriptorMatcherType::kExact ? "_exact" : "_colmap");
  }
};

TEST_P(PairMatcherTest, MatchesEachDistinctPairOnceInBlocks) {
  const std::string path = test::MakeDatabase(Name("pair_matcher_blocks"));
  colmap::Database db(path);
  PairMatcher matcher(test::CpuMatchingOptions(), Kind(), /*block_size=*/1, &db,
                      nullptr);
  // (2, 1) and the repeated (1, 2) are one pair.
  const PairMatchingSummary first = matcher.Match({{1, 2}, {2, 3}, {2, 1}, {1, 2}});
  EXPECT_EQ(first.num_pairs, 2u);
  EXPECT_EQ(first.num_already_matched, 0u);
  EXPECT_EQ(first.num_matched, 2u);
  EXPECT_EQ(first.num_verified, 2u);
  EXPECT_FALSE(first.interrupted);
  EXPECT_EQ(first.blocks_per_rank, std::vector<size_t>{2});
  EXPECT_TRUE(db.ExistsMatches(1, 2));
  EXPECT_TRUE(db.ExistsInlierMatches(2, 3));
  EXPECT_FALSE(db.ExistsMatches(1, 3));
  EXPECT_EQ(ReadVerifiedPairs(db, 15).size(), 2u);
  EXPECT_TRUE(ReadVerifiedPairs(db, 1000).empty());

  // Pairs with matches and geometry are skipped, the new one is matched.
  const PairMatchingSummary second = matcher.Match({{1, 2}, {1, 3}});
  EXPECT_EQ(second.num_already_matched, 1u);
  EXPECT_EQ(second.num_matched, 1u);
  EXPECT_EQ(second.num_verified, 2u);
}

TEST_P(PairMatcherTest, StopsBetweenBlocksAndKeepsWhatItCommitted) {
  const std::string path = test::MakeDatabase(Name("pair_matcher_stop"));
  colmap::Database db(path);
  int polls = 0;
  PairMatcher matcher(test::CpuMatchingOptions(), Kind(), /*block_size=*/1, &db,
                      [&polls] { return ++polls > 1; });
  const PairMatchingSummary summary = matcher.Match({{1, 2}, {2, 3}, {1, 3}});
  EXPECT_TRUE(summary.interrupted);
  EXPECT_EQ(summary.num_matched, 1u);
  EXPECT_TRUE(db.ExistsMatches(1, 2));
  EXPECT_FALSE(db.ExistsMatches(2, 3));
  // A rerun (no stop) matches only the missing pairs.
  PairMatcher rerun(test::CpuMatchingOptions(), Kind(), 100, &db, nullptr);
  const PairMatchingSummary rest = rerun.Match({{1, 2}, {2, 3}, {1, 3}});
  EXPECT_EQ(rest.num_already_matched, 1u);
  EXPECT_EQ(rest.num_matched, 2u);
}

TEST_P(PairMatcherTest, HonoursMinNumInliers) {
  const std::string path = test::MakeDatabase(Name("pair_matcher_min_inliers"));
  colmap::Database db(path);
  colmap::SiftMatchingOptions options = test::CpuMatchingOptions();
  options.min_num_inliers = 1000;  // more than the 200 features
  PairMatcher matcher(options, Kind(), 10, &db, nullptr);
  const PairMatchingSummary summary = matcher.Match({{1, 2}});
  EXPECT_EQ(summary.num_matched, 1u);
  EXPECT_EQ(summary.num_verified, 0u);
}

// A pretest stops at once on Ctrl-C: the block it is in is not written, the
// blocks before it are kept, and a rerun pretests and matches the rest.
TEST_P(PairMatcherTest, StopsInABlocksPretestWithoutWritingIt) {
  const std::string path = test::MakeDatabaseWithAStranger(Name("pair_matcher_pretest_stop"));
  colmap::Database db(path);
  int polls = 0;
  // One thread; polled before each block, and in its pretest before and
  // after its pairs and before each pair (BlockPretester): Ctrl-C before the
  // second block's first pair.
  PairMatcher matcher(test::CpuMatchingOptions(), Kind(), /*block_size=*/2, &db,
                      [&polls] { return ++polls > 7; });
  ImageIdPairs failed;
  const PairMatchingSummary summary = matcher.Match(
      {{1, 2}, {1, 4}, {2, 3}, {3, 4}}, BlockPretester::Untested::kNone, &failed);
  EXPECT_TRUE(summary.interrupted);
  ASSERT_TRUE(summary.pretest);
  EXPECT_TRUE(summary.pretest->interrupted);
  EXPECT_EQ(summary.num_matched, 1u);
  EXPECT_EQ(failed, (ImageIdPairs{{1, 4}}));
  EXPECT_TRUE(db.ExistsMatches(1, 2));
  EXPECT_FALSE(db.ExistsMatches(2, 3));
  EXPECT_EQ(db.NumMatchedImagePairs(), 1u);
  PairMatcher rerun(test::CpuMatchingOptions(), Kind(), 2, &db, nullptr);
  failed.clear();
  const PairMatchingSummary rest = rerun.Match(
      {{1, 2}, {1, 4}, {2, 3}, {3, 4}}, BlockPretester::Untested::kNone, &failed);
  EXPECT_FALSE(rest.interrupted);
  EXPECT_EQ(rest.num_already_matched, 1u);
  EXPECT_EQ(rest.num_matched, 1u);
  EXPECT_EQ(rest.pretest->num_tested, 3u);
  EXPECT_EQ(rest.pretest->num_passed, 2u);
  EXPECT_EQ(rest.num_verified, 2u);
  EXPECT_EQ(failed, (ImageIdPairs{{1, 4}, {3, 4}}));
}

INSTANTIATE_TEST_SUITE_P(Matchers, PairMatcherTest,
                         ::testing::Values(DescriptorMatcherType::kExact,
                                           DescriptorMatcherType::kColmap));

}  // namespace
}  // namespace colmap_ext
