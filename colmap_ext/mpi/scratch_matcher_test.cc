#include "colmap_ext/mpi/scratch_matcher.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "colmap_ext/matching/pair_matching.h"
#include "colmap_ext/database/test_databases.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

std::set<std::pair<colmap::point2D_t, colmap::point2D_t>> AsSet(
    const colmap::FeatureMatches& matches) {
  std::set<std::pair<colmap::point2D_t, colmap::point2D_t>> set;
  for (const auto& m : matches) set.emplace(m.point2D_idx1, m.point2D_idx2);
  return set;
}

TEST(MatchedBlock, EncodesEveryField) {
  MatchedBlock block;
  block.seconds = 1.25;
  MatchedPair pair;
  pair.image_id1 = 3;
  pair.image_id2 = 9;
  pair.matches = {{1, 2}, {3, 4}};
  pair.geometry.config = colmap::TwoViewGeometry::PLANAR;
  pair.geometry.F = Eigen::Matrix3d::Random();
  pair.geometry.E = Eigen::Matrix3d::Random();
  pair.geometry.H = Eigen::Matrix3d::Random();
  pair.geometry.qvec = Eigen::Vector4d::Random();
  pair.geometry.tvec = Eigen::Vector3d::Random();
  pair.geometry.inlier_matches = {{3, 4}};
  block.pairs = {pair, MatchedPair()};
  block.failed = {{4, 7}, {2, 9}};
  block.num_tested = 5;
  block.pretest_seconds = 0.5;
  const MatchedBlock decoded = DecodeMatchedBlock(EncodeMatchedBlock(block));
  EXPECT_EQ(decoded.seconds, 1.25);
  EXPECT_EQ(decoded.failed, block.failed);
  EXPECT_EQ(decoded.num_tested, 5u);
  EXPECT_EQ(decoded.pretest_seconds, 0.5);
  ASSERT_EQ(decoded.pairs.size(), 2u);
  const MatchedPair& d = decoded.pairs[0];
  EXPECT_EQ(d.image_id1, 3u);
  EXPECT_EQ(d.image_id2, 9u);
  EXPECT_EQ(AsSet(d.matches), AsSet(pair.matches));
  EXPECT_EQ(d.geometry.config, colmap::TwoViewGeometry::PLANAR);
  EXPECT_EQ(d.geometry.F, pair.geometry.F);
  EXPECT_EQ(d.geometry.E, pair.geometry.E);
  EXPECT_EQ(d.geometry.H, pair.geometry.H);
  EXPECT_EQ(d.geometry.qvec, pair.geometry.qvec);
  EXPECT_EQ(d.geometry.tvec, pair.geometry.tvec);
  EXPECT_EQ(AsSet(d.geometry.inlier_matches), AsSet(pair.geometry.inlier_matches));
  EXPECT_TRUE(decoded.pairs[1].matches.empty());
}

TEST(MatchedBlock, RejectsTruncatedMessages) {
  MatchedBlock block;
  block.pairs.resize(1);
  block.pairs[0].matches = {{1, 2}};
  const std::string bytes = EncodeMatchedBlock(block);
  for (const size_t size : {size_t{0}, size_t{5}, bytes.size() - 1}) {
    EXPECT_THROW(DecodeMatchedBlock(bytes.substr(0, size)), std::runtime_error)
        << size;
  }
  EXPECT_THROW(DecodeMatchedBlock(bytes + "x"), std::runtime_error);
}

// The scratch path (rows shipped by rank 0, COLMAP's matcher on a scratch
// database, results written by rank 0) stores what COLMAP's matcher stores
// when it matches the survey database itself.
TEST(ScratchMatcher, StoresWhatColmapsMatcherStores) {
  const std::string here = test::MakeDatabase("scratch_here");
  const std::string there = test::MakeDatabase("scratch_there");
  const ImageIdPairs block1 = {{1, 2}, {2, 3}};
  const ImageIdPairs block2 = {{3, 1}};
  {
    colmap::Database db(here);
    PairMatcher matcher(test::CpuMatchingOptions(), BlockMatcherOptions(), 2, &db,
                        nullptr);
    ASSERT_EQ(matcher.Match({{1, 2}, {2, 3}, {3, 1}}).num_matched, 3u);
  }
  {
    colmap::Database db(there);
    MatchingJobMaker maker(there, 10);
    ScratchMatcher scratch(test::CpuMatchingOptions(), BlockMatcherOptions());
    std::set<colmap::image_t> held;
    for (const ImageIdPairs& block : {block1, block2}) {
      const MatchedBlock result = DecodeMatchedBlock(
          EncodeMatchedBlock(scratch.Match(maker.Make(block, &held))));
      ASSERT_EQ(result.pairs.size(), block.size());
      colmap::DatabaseTransaction transaction(&db);
      WriteMatchedPairs(result.pairs, &db);
    }
  }
  colmap::Database a(here), b(there);
  for (const auto& [i, j] : ImageIdPairs{{1, 2}, {2, 3}, {1, 3}}) {
    const colmap::FeatureMatches matches = a.ReadMatches(i, j);
    EXPECT_GE(matches.size(), 150u) << i << "-" << j;
    EXPECT_EQ(AsSet(b.ReadMatches(i, j)), AsSet(matches)) << i << "-" << j;
    const colmap::TwoViewGeometry ga = a.ReadTwoViewGeometry(i, j);
    const colmap::TwoViewGeometry gb = b.ReadTwoViewGeometry(i, j);
    EXPECT_EQ(gb.config, ga.config) << i << "-" << j;
    EXPECT_EQ(AsSet(gb.inlier_matches), AsSet(ga.inlier_matches)) << i << "-" << j;
  }
}

// A rank keeps the images of its last block: a block on the same images
// carries no rows, a block with one new image carries that image's only.
TEST(MatchingJobMaker, SendsOnlyTheImagesARankLacks) {
  const std::string path = test::MakeDatabase("scratch_held");
  MatchingJobMaker maker(path, 10);
  std::set<colmap::image_t> held;
  const size_t first = maker.Make({{1, 2}}, &held).size();
  EXPECT_EQ(held, (std::set<colmap::image_t>{1, 2}));
  const size_t same = maker.Make({{2, 1}}, &held).size();
  const size_t one_new = maker.Make({{2, 3}}, &held).size();
  EXPECT_EQ(held, (std::set<colmap::image_t>{2, 3}));
  // The pretest byte, the pair list and four empty row counts.
  EXPECT_EQ(same, 1u + 4u + 8u + 4u * 4u);
  EXPECT_GT(one_new, same + 200u * 128u);  // one image's descriptors
  EXPECT_LT(one_new, first - 200u * 128u);  // not two
  ScratchMatcher scratch(test::CpuMatchingOptions(), BlockMatcherOptions());
  held.clear();
  EXPECT_EQ(scratch.Match(maker.Make({{1, 2}}, &held)).pairs.size(), 1u);
  EXPECT_EQ(scratch.Match(maker.Make({{2, 3}}, &held)).pairs.size(), 1u);
  EXPECT_EQ(scratch.Match(maker.Make({{2, 3}}, &held)).pairs.size(), 1u);
}

// A pretested block: on a rank (the scratch path) the same pairs fail, pass
// and are stored as when this process pretests and matches it; only the
// passing pairs are matched, wherever it runs.
TEST(ScratchMatcher, PretestsABlockAsThisProcessDoes) {
  const std::string here = test::MakeDatabaseWithAStranger("scratch_pretest_here");
  const std::string there = test::MakeDatabaseWithAStranger("scratch_pretest_there");
  const ImageIdPairs block = {{1, 4}, {1, 2}, {2, 3}, {3, 4}};
  ImageIdPairs failed_here;
  {
    colmap::Database db(here);
    PairMatcher matcher(test::CpuMatchingOptions(), BlockMatcherOptions(), 10, &db,
                        nullptr);
    const PairMatchingSummary summary =
        matcher.Match(block, BlockPretester::Untested::kNone, &failed_here);
    EXPECT_EQ(summary.num_pairs, 2u);
    EXPECT_EQ(summary.num_matched, 2u);
    ASSERT_TRUE(summary.pretest);
    EXPECT_EQ(summary.pretest->num_pairs, 4u);
    EXPECT_EQ(summary.pretest->num_tested, 4u);
    EXPECT_EQ(summary.pretest->num_passed, 2u);
  }
  EXPECT_EQ(failed_here, (ImageIdPairs{{1, 4}, {3, 4}}));
  colmap::Database db(there);
  MatchingJobMaker maker(there, 10);
  ScratchMatcher scratch(test::CpuMatchingOptions(), BlockMatcherOptions());
  std::set<colmap::image_t> held;
  const MatchedBlock result = DecodeMatchedBlock(EncodeMatchedBlock(
      scratch.Match(maker.Make(block, &held, BlockPretester::Untested::kNone))));
  EXPECT_EQ(result.failed, failed_here);
  EXPECT_EQ(result.num_tested, 4u);
  ASSERT_EQ(result.pairs.size(), 2u);
  colmap::Database a(here);
  for (const MatchedPair& pair : result.pairs) {
    EXPECT_EQ(AsSet(pair.matches), AsSet(a.ReadMatches(pair.image_id1, pair.image_id2)));
  }
  EXPECT_FALSE(a.ExistsMatches(1, 4));
  // Images with at most pretest.num_features features (all 200 here) pass
  // untested when the stage says so: the whole block is matched.
  const MatchedBlock whole = scratch.Match(
      maker.Make(block, &held, BlockPretester::Untested::kWholeImages));
  EXPECT_TRUE(whole.failed.empty());
  EXPECT_EQ(whole.num_tested, 0u);
  EXPECT_EQ(whole.pairs.size(), 4u);
}

// A pair with matches but no geometry (an older, interrupted run) is
// replaced, as COLMAP's matcher replaces it.
TEST(WriteMatchedPairs, ReplacesAPartialPair) {
  const std::string path = test::MakeDatabase("scratch_partial");
  colmap::Database db(path);
  db.WriteMatches(1, 2, {{0, 0}});
  MatchedPair pair;
  pair.image_id1 = 1;
  pair.image_id2 = 2;
  pair.matches = {{4, 4}, {5, 5}};
  pair.geometry.config = colmap::TwoViewGeometry::CALIBRATED;
  pair.geometry.inlier_matches = {{4, 4}};
  WriteMatchedPairs({pair}, &db);
  EXPECT_EQ(db.ReadMatches(1, 2).size(), 2u);
  EXPECT_EQ(db.ReadTwoViewGeometry(1, 2).inlier_matches.size(), 1u);
}

}  // namespace
}  // namespace colmap_ext
