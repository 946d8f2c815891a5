#include "retrieval/topup_pairs.h"

#include <gtest/gtest.h>

#include <algorithm>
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

// min_partners alone decides (partner_ratio 0) unless a ratio is given.
TopUpOptions Options(int min_partners, int num_neighbors, double partner_ratio = 0) {
  TopUpOptions options;
  options.min_partners = min_partners;
  options.num_neighbors = num_neighbors;
  options.partner_ratio = partner_ratio;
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

// A strip of 12 images, each verified with the next three: partners 3, 4,
// 5 at the ends, 6 in the middle; all below 8.
std::vector<VerifiedPair> Strip() {
  std::vector<VerifiedPair> verified;
  for (uint32_t a = 1; a <= 12; ++a) {
    for (uint32_t b = a + 1; b <= std::min<uint32_t>(12, a + 3); ++b) {
      verified.push_back({a, b, 100});
    }
  }
  return verified;
}

bool Has(const ImageIdPairs& pairs, uint32_t a, uint32_t b) {
  return std::find(pairs.begin(), pairs.end(), std::make_pair(a, b)) != pairs.end();
}

TEST(TopUpCandidates, InAStripOnlyImagesWeakerThanTheirPartnersAreWeak) {
  std::vector<uint32_t> images;
  for (uint32_t i = 1; i <= 12; ++i) images.push_back(i);
  const auto ranked = [&images](uint32_t, int) { return images; };
  const auto tried = [](uint32_t a, uint32_t b) {
    return std::max(a, b) - std::min(a, b) <= 3;
  };
  int num_weak = -1;
  // min_partners alone: every image is weak, every untried pair (4 or more
  // apart: 8 + 7 + ... + 1) a candidate.
  const ImageIdPairs all =
      TopUpCandidates(images, Strip(), Options(8, 12), ranked, tried, &num_weak);
  EXPECT_EQ(all.size(), 36u);
  EXPECT_EQ(num_weak, 12);
  EXPECT_TRUE(Has(all, 5, 9));
  // Image 1: 3 partners whose own are 4, 5, 6 (median 5); 2: 4 (3, 5, 6, 6:
  // 5.5); 3: 5 (3, 4, 6, 6, 6: 6); 4: 6 (3, 4, 5, 6, 6, 6: 5.5). At 0.75
  // images 1 (3 < 3.75), 2 (4 < 4.125) and their mirrors 12 and 11 are
  // weak, 3 (5 >= 4.5) and the rest are not: the pairs of 1, 2, 11, 12.
  const ImageIdPairs ends =
      TopUpCandidates(images, Strip(), Options(8, 12, 0.75), ranked, tried, &num_weak);
  EXPECT_EQ(num_weak, 4);
  EXPECT_EQ(ends.size(), 8u + 7u + 5u + 6u);
  EXPECT_FALSE(Has(ends, 5, 9));
  for (const auto& [a, b] : ends) {
    EXPECT_TRUE(a <= 2 || b >= 11) << a << "-" << b;
  }
  // At 0.5 none is: 1 has 3 >= 2.5, 2 has 4 >= 2.75.
  EXPECT_TRUE(TopUpCandidates(images, Strip(), Options(8, 12, 0.5), ranked, tried,
                              &num_weak)
                  .empty());
  EXPECT_EQ(num_weak, 0);
}

TEST(TopUpCandidates, AnImageWithoutPartnersIsWeakAtAnyRatio) {
  int num_weak = -1;
  EXPECT_EQ(TopUpCandidates(kImages, Graph(), Options(1, 1, 1.0), Ranked, Verified,
                            &num_weak),
            (ImageIdPairs{{4, 5}}));
  EXPECT_EQ(num_weak, 1);
}

// Two flights that no verified pair joins: 1-4 (each with 3 partners) and
// 5-7 (each with 2, as many as their own partners have: not weak by count).
TEST(TopUpCandidates, ImagesCutOffFromTheLargestPartAreWeak) {
  const std::vector<uint32_t> images = {1, 2, 3, 4, 5, 6, 7};
  const std::vector<VerifiedPair> verified = {
      {1, 2, 90}, {1, 3, 80}, {1, 4, 70}, {2, 3, 60}, {2, 4, 50}, {3, 4, 40},
      {5, 6, 90}, {5, 7, 80}, {6, 7, 70}};
  const auto ranked = [&images](uint32_t, int) { return images; };
  const auto tried = [&verified](uint32_t a, uint32_t b) {
    for (const auto& p : verified) {
      if (std::minmax(a, b) == std::minmax(p.image_id1, p.image_id2)) return true;
    }
    return false;
  };
  int num_weak = -1;
  const ImageIdPairs pairs =
      TopUpCandidates(images, verified, Options(2, 7, 0.75), ranked, tried, &num_weak);
  EXPECT_EQ(num_weak, 3);
  // Every pair across the two parts, and none within either.
  EXPECT_EQ(pairs.size(), 12u);
  for (const auto& [a, b] : pairs) EXPECT_TRUE(a <= 4 && b >= 5) << a << "-" << b;
  // Joined by one pair, the second flight is one part with the first: its
  // images are not weak (2-3 partners, as their partners).
  auto joined = verified;
  joined.push_back({4, 5, 30});
  EXPECT_TRUE(TopUpCandidates(images, joined, Options(2, 7, 0.75), ranked, tried,
                              &num_weak)
                  .empty());
  EXPECT_EQ(num_weak, 0);
  // Without a top-up (min_partners 0) nothing is weak, cut off or not.
  EXPECT_TRUE(
      TopUpCandidates(images, verified, Options(0, 7), ranked, tried, &num_weak).empty());
  EXPECT_EQ(num_weak, 0);
}

TEST(TopUpOptions, Check) {
  EXPECT_TRUE(Options(0, 1).Check());
  EXPECT_FALSE(Options(-1, 1).Check());
  EXPECT_FALSE(Options(8, 0).Check());
  EXPECT_TRUE(Options(8, 1, 1.0).Check());
  EXPECT_FALSE(Options(8, 1, -0.1).Check());
  EXPECT_FALSE(Options(8, 1, 1.5).Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
