#include "retrieval/expansion_pairs.h"

#include <gtest/gtest.h>

#include <map>

namespace colmap_ext {
namespace retrieval {
namespace {

// 0-1 (100), 1-2 (50), 0-3 (20), 3-2 (30), 2-4 (10). Closing pairs:
// (0,2) through 1 and 3: 2 common, strength 50 + 20 = 70;
// (1,3) through 0 and 2: 2 common, strength 20 + 30 = 50;
// (1,4) and (3,4) through 2: 1 common, strength 10 each.
std::vector<VerifiedPair> Graph() {
  return {{0, 1, 100}, {1, 2, 50}, {0, 3, 20}, {3, 2, 30}, {2, 4, 10}};
}

const auto kNothingTried = [](uint32_t, uint32_t) { return false; };

// The triangles alone (no chained matches asked), `cap` per image.
ExpansionOptions Triangles(const int cap) {
  ExpansionOptions options;
  options.max_pairs_per_image = cap;
  options.min_chained_matches = 0;
  return options;
}

TEST(ExpansionCandidates, AllClosingPairsUnderALooseCap) {
  EXPECT_EQ(ExpansionCandidates(Graph(), Triangles(10), kNothingTried),
            (ImageIdPairs{{0, 2}, {1, 3}, {1, 4}, {3, 4}}));
}

TEST(ExpansionCandidates, EachImageKeepsItsBestCandidates) {
  // Image 1 prefers (1,3) over (1,4), image 3 (1,3) over (3,4); image 4's tie
  // between (1,4) and (3,4) goes to the smaller pair.
  EXPECT_EQ(ExpansionCandidates(Graph(), Triangles(1), kNothingTried),
            (ImageIdPairs{{0, 2}, {1, 3}, {1, 4}}));
}

TEST(ExpansionCandidates, TriedPairsAreNotProposedAgain) {
  const auto tried = [](uint32_t a, uint32_t b) { return a == 1 && b == 3; };
  EXPECT_EQ(ExpansionCandidates(Graph(), Triangles(1), tried),
            (ImageIdPairs{{0, 2}, {1, 4}, {3, 4}}));
}

TEST(ExpansionCandidates, VerifiedPairsSelfPairsAndDuplicatesAreIgnored) {
  // A complete triangle has nothing to close; a repeated pair (either
  // order) and a self pair add no candidates.
  const std::vector<VerifiedPair> triangle = {
      {0, 1, 30}, {1, 2, 30}, {2, 0, 30}, {1, 0, 30}, {2, 2, 99}};
  EXPECT_TRUE(ExpansionCandidates(triangle, Triangles(5), kNothingTried).empty());
  EXPECT_TRUE(ExpansionCandidates({}, Triangles(5), kNothingTried).empty());
}

// Keypoints of b inlier with a: for the graph above, (0,2) is chained by
// 20 keypoints through 1 and 5 through 3; (1,3) by 10 through 0 and 2
// each; (1,4) by none, (3,4) by 10, through 2.
std::vector<uint32_t> Range(const uint32_t begin, const uint32_t end) {
  std::vector<uint32_t> r;
  for (uint32_t k = begin; k < end; ++k) r.push_back(k);
  return r;
}
std::vector<uint32_t> GraphKeypoints(const uint32_t b, const uint32_t a) {
  const std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> of = {
      {{1, 0}, Range(0, 100)},  {{1, 2}, Range(80, 130)},
      {{3, 0}, Range(0, 20)},   {{3, 2}, Range(15, 45)},
      {{0, 1}, Range(0, 100)},  {{0, 3}, Range(90, 110)},
      {{2, 1}, Range(0, 50)},   {{2, 3}, Range(40, 70)},
      {{2, 4}, Range(54, 64)},
  };
  return of.at({b, a});
}

TEST(ExpansionCandidates, ChainedMatchesDecide) {
  // Summed over the common neighbours: (0,2) 20 + 5 = 25, (1,3) 10 + 10 =
  // 20, (3,4) 10 (2's keypoints 54-63 with 4, 40-69 with 3), (1,4) 0.
  ExpansionOptions options;
  options.max_pairs_per_image = 10;
  options.min_chained_matches = 20;
  EXPECT_EQ(ExpansionCandidates(Graph(), options, kNothingTried, GraphKeypoints),
            (ImageIdPairs{{0, 2}, {1, 3}}));
  options.min_chained_matches = 10;
  EXPECT_EQ(ExpansionCandidates(Graph(), options, kNothingTried, GraphKeypoints),
            (ImageIdPairs{{0, 2}, {1, 3}, {3, 4}}));
  options.min_chained_matches = 26;
  EXPECT_TRUE(ExpansionCandidates(Graph(), options, kNothingTried, GraphKeypoints).empty());
}

TEST(ExpansionCandidates, ChainedMatchesRankBeforeTheTriangles) {
  // With 2's keypoints 40-69 inlier with 4, image 4's candidates are (3,4),
  // chained by 30, and (1,4) by 10: it keeps (3,4), where the triangles
  // alone (a tie of one neighbour each) give it (1,4).
  const auto keypoints = [](uint32_t b, uint32_t a) {
    return b == 2 && a == 4 ? Range(40, 70) : GraphKeypoints(b, a);
  };
  ExpansionOptions options;
  options.max_pairs_per_image = 1;
  options.min_chained_matches = 1;
  EXPECT_EQ(ExpansionCandidates(Graph(), options, kNothingTried, keypoints),
            (ImageIdPairs{{0, 2}, {1, 3}, {3, 4}}));
  EXPECT_EQ(ExpansionCandidates(Graph(), Triangles(1), kNothingTried),
            (ImageIdPairs{{0, 2}, {1, 3}, {1, 4}}));
}

TEST(ExpansionCandidates, TriedPairsReadNoKeypoints) {
  // Every closing pair tried: no keypoints are read at all.
  int reads = 0;
  const auto counting = [&reads](uint32_t b, uint32_t a) {
    ++reads;
    return GraphKeypoints(b, a);
  };
  EXPECT_TRUE(ExpansionCandidates(Graph(), ExpansionOptions(),
                              [](uint32_t, uint32_t) { return true; }, counting)
                  .empty());
  EXPECT_EQ(reads, 0);
}

TEST(ExpansionCandidates, OnlyTheImagesThatKeepChoose) {
  // Image 4 alone keeps: its best, (1,4) over (3,4) by the smaller pair.
  EXPECT_EQ(ExpansionCandidates(Graph(), Triangles(1), kNothingTried, nullptr,
                                [](uint32_t image) { return image == 4; }),
            (ImageIdPairs{{1, 4}}));
  // Images 1 and 3 keep their shared best, (1,3), and nothing else.
  EXPECT_EQ(ExpansionCandidates(Graph(), Triangles(1), kNothingTried, nullptr,
                                [](uint32_t image) { return image == 1 || image == 3; }),
            (ImageIdPairs{{1, 3}}));
  EXPECT_TRUE(ExpansionCandidates(Graph(), Triangles(5), kNothingTried, nullptr,
                                  [](uint32_t) { return false; })
                  .empty());
}

TEST(ImagesGainingStrongPartners, StrongerThanTheWeakestOfTheStrongest) {
  // Before, each image's partners' inliers: 0: 100, 20; 1: 100, 50;
  // 2: 50, 30, 10; 3: 30, 20; 4: 10.
  const std::vector<VerifiedPair> before = Graph();
  // With 2 strong partners 0's bar is 20: a new partner of 60 enters its
  // strongest two, one of 15 does not; 5 had none, so any counts for it.
  EXPECT_EQ(ImagesGainingStrongPartners(before, {{0, 5, 60}}, 2),
            (std::vector<uint32_t>{0, 5}));
  EXPECT_EQ(ImagesGainingStrongPartners(before, {{0, 5, 15}}, 2),
            (std::vector<uint32_t>{5}));
  // 4 had one partner: any new one counts; for 0, equal is not stronger.
  EXPECT_EQ(ImagesGainingStrongPartners(before, {{4, 0, 20}}, 2),
            (std::vector<uint32_t>{4}));
  // 1's bar is 50, 3's 20.
  EXPECT_EQ(ImagesGainingStrongPartners(before, {{1, 3, 50}}, 2),
            (std::vector<uint32_t>{3}));
  // A pair known before, in either order, and self pairs give nothing.
  EXPECT_TRUE(ImagesGainingStrongPartners(before, {{1, 0, 500}, {4, 4, 99}}, 2)
                  .empty());
  EXPECT_TRUE(ImagesGainingStrongPartners(before, {}, 2).empty());
  // With one strong partner each image needs its best beaten: 3's best
  // is 30, 1's is 100.
  EXPECT_EQ(ImagesGainingStrongPartners(before, {{1, 3, 40}}, 1),
            (std::vector<uint32_t>{3}));
}

TEST(ExpansionOptions, Ranges) {
  ExpansionOptions options;
  EXPECT_TRUE(options.Check());
  options.min_chained_matches = -1;
  EXPECT_FALSE(options.Check());
  options.min_chained_matches = 0;
  options.max_pairs_per_image = 0;
  EXPECT_FALSE(options.Check());
  options.max_pairs_per_image = 8;
  options.num_strong_partners = 0;
  EXPECT_FALSE(options.Check());
  options.num_strong_partners = 10;
  options.max_follow_up_rounds = -1;
  EXPECT_FALSE(options.Check());
  options.max_follow_up_rounds = 0;
  EXPECT_TRUE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
