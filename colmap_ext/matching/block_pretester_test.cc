#include "colmap_ext/matching/block_pretester.h"

#include <gtest/gtest.h>

#include "colmap_ext/database/test_databases.h"

namespace colmap_ext {
namespace {

TEST(BlockPretester, PassesTheViewsOfOnePlaneAndNotAStranger) {
  const std::string path = test::MakeDatabaseWithAStranger("pretest_plane");
  colmap::Database db(path);
  BlockPretester pretester(test::CpuMatchingOptions(), retrieval::PretestOptions(), 10,
                          &db, nullptr);
  PretestFigures figures;
  retrieval::ImageIdPairs failed;
  const retrieval::ImageIdPairs passed = pretester.Filter(
      {{1, 2}, {1, 4}, {2, 3}, {3, 4}, {1, 3}}, &figures,
      BlockPretester::Untested::kNone, &failed);
  EXPECT_EQ(passed, (retrieval::ImageIdPairs{{1, 2}, {2, 3}, {1, 3}}));
  EXPECT_EQ(failed, (retrieval::ImageIdPairs{{1, 4}, {3, 4}}));
  EXPECT_EQ(figures.num_pairs, 5u);
  EXPECT_EQ(figures.num_tested, 5u);
  EXPECT_EQ(figures.num_passed, 3u);
  EXPECT_FALSE(figures.interrupted);
  // The database is only read.
  EXPECT_EQ(db.NumMatches(), 0u);
}

TEST(BlockPretester, APairMatchedAlreadyPassesUntested) {
  const std::string path = test::MakeDatabaseWithAStranger("pretest_matched");
  colmap::Database db(path);
  // The stranger's pair, matched and verified by an earlier run.
  colmap::FeatureMatches matches = {{0, 0}, {1, 1}};
  db.WriteMatches(1, 4, matches);
  colmap::TwoViewGeometry geometry;
  geometry.inlier_matches = matches;
  geometry.config = colmap::TwoViewGeometry::UNCALIBRATED;
  db.WriteTwoViewGeometry(1, 4, geometry);
  BlockPretester pretester(test::CpuMatchingOptions(), retrieval::PretestOptions(), 10,
                          &db, nullptr);
  PretestFigures figures;
  EXPECT_EQ(pretester.Filter({{1, 4}, {3, 4}}, &figures),
            (retrieval::ImageIdPairs{{1, 4}}));
  EXPECT_EQ(figures.num_tested, 1u);
  EXPECT_EQ(figures.num_passed, 1u);
}

TEST(BlockPretester, WholeImagesPassUntestedWhenAsked) {
  const std::string path = test::MakeDatabaseWithAStranger("pretest_whole");
  colmap::Database db(path);
  // 200 features per image: the default 2,000 would match them all.
  BlockPretester pretester(test::CpuMatchingOptions(), retrieval::PretestOptions(), 10,
                          &db, nullptr);
  PretestFigures figures;
  EXPECT_EQ(pretester.Filter({{1, 4}}, &figures, BlockPretester::Untested::kWholeImages),
            (retrieval::ImageIdPairs{{1, 4}}));
  EXPECT_EQ(figures.num_tested, 0u);
  EXPECT_TRUE(pretester.Filter({{1, 4}}, &figures).empty());
  EXPECT_EQ(figures.num_tested, 1u);
  // With 100 pretest features of 200 the images are not whole: tested.
  retrieval::PretestOptions options;
  options.num_features = 100;
  BlockPretester partial(test::CpuMatchingOptions(), options, 10, &db, nullptr);
  EXPECT_TRUE(partial.Filter({{1, 4}}, &figures, BlockPretester::Untested::kWholeImages)
                  .empty());
  EXPECT_EQ(figures.num_tested, 1u);
}

TEST(BlockPretester, StopsWhenAsked) {
  const std::string path = test::MakeDatabaseWithAStranger("pretest_stop");
  colmap::Database db(path);
  BlockPretester pretester(test::CpuMatchingOptions(), retrieval::PretestOptions(), 10,
                          &db, [] { return true; });
  PretestFigures figures;
  retrieval::ImageIdPairs failed;
  EXPECT_TRUE(pretester.Filter({{1, 2}, {2, 3}}, &figures,
                               BlockPretester::Untested::kNone, &failed)
                  .empty());
  EXPECT_TRUE(failed.empty());
  EXPECT_TRUE(figures.interrupted);
  EXPECT_EQ(figures.num_passed, 0u);
}

TEST(BlockPretester, StopsBetweenPairsOfAChunk) {
  const std::string path = test::MakeDatabaseWithAStranger("pretest_stop_between");
  colmap::Database db(path);
  // One thread: the first poll is before the chunk, the next before each
  // pair; Ctrl-C arrives after the first pair.
  int polls = 0;
  BlockPretester pretester(test::CpuMatchingOptions(), retrieval::PretestOptions(), 10,
                          &db, [&polls] { return ++polls > 2; });
  PretestFigures figures;
  EXPECT_TRUE(pretester.Filter({{1, 2}, {2, 3}, {1, 3}}, &figures).empty());
  EXPECT_TRUE(figures.interrupted);
  EXPECT_EQ(figures.num_passed, 0u);
  // Polled before the chunk, before each of its pairs and after it.
  EXPECT_EQ(polls, 5);
}

TEST(BlockPretester, AHigherBarFailsAPairThatPassedALowerOne) {
  const std::string path = test::MakeDatabaseWithAStranger("pretest_bar");
  colmap::Database db(path);
  // 200 features of each view, all inliers of the shift: 200 passes, 201 not.
  retrieval::PretestOptions options;
  options.min_num_inliers = 201;
  BlockPretester strict(test::CpuMatchingOptions(), options, 10, &db, nullptr);
  PretestFigures figures;
  EXPECT_TRUE(strict.Filter({{1, 2}}, &figures).empty());
  options.min_num_inliers = 150;
  BlockPretester loose(test::CpuMatchingOptions(), options, 10, &db, nullptr);
  EXPECT_EQ(loose.Filter({{1, 2}}, &figures), (retrieval::ImageIdPairs{{1, 2}}));
}

}  // namespace
}  // namespace colmap_ext
