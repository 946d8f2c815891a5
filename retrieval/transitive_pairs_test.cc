#include "retrieval/transitive_pairs.h"

#include <gtest/gtest.h>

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

TEST(TransitivePairs, AllClosingPairsUnderALooseCap) {
  EXPECT_EQ(TransitivePairs(Graph(), 10, kNothingTried),
            (ImageIdPairs{{0, 2}, {1, 3}, {1, 4}, {3, 4}}));
}

TEST(TransitivePairs, EachImageKeepsItsBestCandidates) {
  // Image 1 prefers (1,3) over (1,4), image 3 (1,3) over (3,4); image 4's tie
  // between (1,4) and (3,4) goes to the smaller pair.
  EXPECT_EQ(TransitivePairs(Graph(), 1, kNothingTried),
            (ImageIdPairs{{0, 2}, {1, 3}, {1, 4}}));
}

TEST(TransitivePairs, TriedPairsAreNotProposedAgain) {
  const auto tried = [](uint32_t a, uint32_t b) { return a == 1 && b == 3; };
  EXPECT_EQ(TransitivePairs(Graph(), 1, tried),
            (ImageIdPairs{{0, 2}, {1, 4}, {3, 4}}));
}

TEST(TransitivePairs, VerifiedPairsSelfPairsAndDuplicatesAreIgnored) {
  // A complete triangle has nothing to close; a repeated pair (either
  // order) and a self pair add no candidates.
  const std::vector<VerifiedPair> triangle = {
      {0, 1, 30}, {1, 2, 30}, {2, 0, 30}, {1, 0, 30}, {2, 2, 99}};
  EXPECT_TRUE(TransitivePairs(triangle, 5, kNothingTried).empty());
  EXPECT_TRUE(TransitivePairs({}, 5, kNothingTried).empty());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
