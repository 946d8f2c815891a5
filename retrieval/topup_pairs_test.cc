#include "retrieval/topup_pairs.h"

#include <gtest/gtest.h>

#include <map>

namespace colmap_ext {
namespace retrieval {
namespace {

// Images 1-5. Verified: 1-2, 1-3, 2-3, 3-4; image 5 has no partner.
// Partners: 1: 2, 2: 2, 3: 3, 4: 1, 5: 0.
std::vector<VerifiedPair> Graph() {
  return {{1, 2, 100}, {1, 3, 50}, {2, 3, 40}, {3, 4, 20}};
}

const std::vector<uint32_t> kImages = {1, 2, 3, 4, 5};

// Each image's ranking: the others in a fixed order.
std::vector<uint32_t> Ranked(uint32_t image, int count) {
  const std::map<uint32_t, std::vector<uint32_t>> rankings = {
      {1, {2, 3, 4, 5}}, {2, {1, 3, 5, 4}}, {3, {4, 1, 2, 5}},
      {4, {3, 5, 1, 2}}, {5, {4, 3, 2, 1}}};
  std::vector<uint32_t> ranked = rankings.at(image);
  ranked.resize(std::min<size_t>(ranked.size(), count));
  return ranked;
}

bool Verified(uint32_t a, uint32_t b) {
  for (const auto& p : Graph()) {
    if ((p.image_id1 == a && p.image_id2 == b) ||
        (p.image_id1 == b && p.image_id2 == a)) {
      return true;
    }
  }
  return false;
}

TopUpOptions Options(int min_partners, int num_neighbors) {
  TopUpOptions options;
  options.min_partners = min_partners;
  options.num_neighbors = num_neighbors;
  return options;
}

TEST(TopUpCandidates, OnlyWeakImagesTakeTheirRankedNeighbours) {
  // Below 2 partners: images 4 and 5. 4's top 2: 3 (tried), 5; 5's: 4, 3.
  int num_weak = -1;
  EXPECT_EQ(TopUpCandidates(kImages, Graph(), Options(2, 2), Ranked, Verified,
                            &num_weak),
            (ImageIdPairs{{4, 5}, {3, 5}}));
  EXPECT_EQ(num_weak, 2);
}

TEST(TopUpCandidates, ThePairsTriedAreLeftOut) {
  const auto tried = [](uint32_t a, uint32_t b) {
    return Verified(a, b) || (std::min(a, b) == 4 && std::max(a, b) == 5);
  };
  EXPECT_EQ(TopUpCandidates(kImages, Graph(), Options(2, 3), Ranked, tried),
            (ImageIdPairs{{1, 4}, {2, 5}, {3, 5}}));
}

TEST(TopUpCandidates, AWeakImageInAnotherImagesRanking) {
  // Partners 1: 3, 2: 2, 3: 2, 4: 1; below 2 only image 4, whose own top 1
  // is image 1 (tried). Image 2 has 4 as its top 1: that pair is a candidate.
  const std::vector<VerifiedPair> verified = {
      {1, 2, 30}, {1, 3, 30}, {1, 4, 30}, {2, 3, 30}};
  const auto ranked = [](uint32_t image, int) {
    const std::map<uint32_t, std::vector<uint32_t>> top = {
        {1, {4}}, {2, {4}}, {3, {1}}, {4, {1}}};
    return top.at(image);
  };
  const auto tried = [&verified](uint32_t a, uint32_t b) {
    for (const auto& p : verified) {
      if (std::minmax(a, b) == std::minmax(p.image_id1, p.image_id2)) return true;
    }
    return false;
  };
  int num_weak = -1;
  EXPECT_EQ(TopUpCandidates({1, 2, 3, 4}, verified, Options(2, 1), ranked, tried,
                            &num_weak),
            (ImageIdPairs{{2, 4}}));
  EXPECT_EQ(num_weak, 1);
}

TEST(TopUpCandidates, ZeroMinPartnersGivesNone) {
  int num_weak = -1;
  EXPECT_TRUE(TopUpCandidates(kImages, Graph(), Options(0, 4), Ranked, Verified,
                              &num_weak)
                  .empty());
  EXPECT_EQ(num_weak, 0);
}

TEST(TopUpCandidates, EveryImageBelowAHighBarAndEachPairOnce) {
  // Every image is weak below 10 partners; with the whole ranking each
  // untried pair comes once, from the first image whose ranking has it.
  const ImageIdPairs candidates =
      TopUpCandidates(kImages, Graph(), Options(10, 4), Ranked, Verified);
  EXPECT_EQ(candidates, (ImageIdPairs{{1, 4}, {1, 5}, {2, 5}, {2, 4}, {3, 5}, {4, 5}}));
}

TEST(TopUpOptions, Check) {
  EXPECT_TRUE(Options(0, 1).Check());
  EXPECT_FALSE(Options(-1, 1).Check());
  EXPECT_FALSE(Options(8, 0).Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
