#include "retrieval/position_priors.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

// A grid of `columns` x `rows` priors, `dx` and `dy` metres apart, from
// (x0, y0); row by row.
std::vector<PositionPrior> Grid(int columns, int rows, double dx, double dy,
                                double x0 = 100, double y0 = 100) {
  std::vector<PositionPrior> priors;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      priors.emplace_back(Eigen::Vector3d(x0 + c * dx, y0 + r * dy, 50));
    }
  }
  return priors;
}

// Every other image as a neighbour of `query`, in id order.
std::vector<Neighbor> AllBut(int query, int n) {
  std::vector<Neighbor> all;
  for (int i = 0; i < n; ++i) {
    if (i != query) all.push_back({i, static_cast<float>(all.size())});
  }
  return all;
}

std::vector<int> Ids(const std::vector<Neighbor>& neighbors) {
  std::vector<int> ids;
  for (const Neighbor& n : neighbors) ids.push_back(n.id);
  return ids;
}

TEST(PriorGate, GridKeepsNeighboursWithinSixSpacingsInTheirOrder) {
  const auto priors = Grid(12, 3, 10, 20);  // strips 20 m apart, 10 m along
  PriorOptions options;
  options.gate_spacings = 6;
  const PriorGate gate(options, priors);
  EXPECT_TRUE(gate.Active());
  EXPECT_EQ(gate.Summary().num_usable, 36);
  EXPECT_DOUBLE_EQ(gate.Summary().median_spacing, 10);
  EXPECT_DOUBLE_EQ(gate.Radius(0), 60);
  // Image 0 at (100, 100): x within 60 m on its strip, and the next strip
  // (20 m) within sqrt(60^2 - 20^2) = 56.6 m, the third (40 m) within 44.7.
  std::vector<int> expected = {1, 2, 3, 4, 5, 6, 12, 13, 14, 15, 16, 17, 24, 25, 26, 27, 28};
  EXPECT_EQ(Ids(gate.Filter(0, AllBut(0, 36))), expected);
  // The order of the descriptor ranking is kept.
  std::vector<Neighbor> reversed = AllBut(0, 36);
  std::reverse(reversed.begin(), reversed.end());
  std::reverse(expected.begin(), expected.end());
  EXPECT_EQ(Ids(gate.Filter(0, reversed)), expected);
}

TEST(PriorGate, EachFlightGetsTheRadiusOfItsOwnSpacing) {
  auto priors = Grid(10, 2, 10, 20);            // low flight, 10 m spacing
  const auto high = Grid(10, 2, 40, 80, 5000);  // high flight, 40 m
  priors.insert(priors.end(), high.begin(), high.end());
  PriorOptions options;
  options.gate_spacings = 6;
  const PriorGate gate(options, priors);
  EXPECT_DOUBLE_EQ(gate.Radius(0), 60);
  EXPECT_DOUBLE_EQ(gate.Radius(20), 240);
  // The high flight's first image keeps its strip up to 240 m (6 images)
  // and the next strip (80 m away) within 226 m (6 images).
  EXPECT_EQ(gate.Filter(20, AllBut(20, 40)).size(), 12u);
}

TEST(PriorGate, AcrossTheTrackTheGateReachesAcrossScaleTimesFarther) {
  const auto priors = Grid(12, 5, 10, 20);  // 5 strips 20 m apart, 10 m along
  PriorOptions options;
  options.gate_spacings = 3;  // 30 m
  const int query = 2 * 12 + 1;  // (110, 140), the middle strip
  const PriorGate plain(options, priors);
  // The track runs along the strip (its nearest prior is on it).
  EXPECT_NEAR(std::abs(plain.Track(query).x()), 1, 1e-12);
  EXPECT_DOUBLE_EQ(plain.FootprintDistance(query, 1), 40);  // (110, 100)
  // Plain distances: the strips 40 m away are beyond 30 m.
  std::vector<int> expected = {12, 13, 14, 15, 24, 26, 27, 28, 36, 37, 38, 39};
  EXPECT_EQ(Ids(plain.Filter(query, AllBut(query, 60))), expected);
  options.across_scale = 2;
  const PriorGate wide(options, priors);
  // 40 m across counts 20: those strips pass within sqrt(30^2 - 20^2) =
  // 22.4 m along, the next ones (20 m across: 10) within 28.3 m; along the
  // strip nothing changes.
  EXPECT_DOUBLE_EQ(wide.FootprintDistance(query, 1), 20);
  EXPECT_DOUBLE_EQ(wide.FootprintDistance(query, query + 2), 20);
  expected = {0, 1, 2, 3, 12, 13, 14, 15, 24, 26, 27, 28, 36, 37, 38, 39, 48, 49, 50, 51};
  EXPECT_EQ(Ids(wide.Filter(query, AllBut(query, 60))), expected);
}

// A gate reshaped (the learned gate) is the gate built with that shape:
// the same radii, distances and choices, the summary says the new shape.
TEST(PriorGate, SetShapeGivesTheGateBuiltWithThatShape) {
  const auto priors = Grid(12, 5, 10, 20);
  PriorOptions options;
  options.gate_spacings = 3;
  PriorGate reshaped(options, priors);
  options.gate_spacings = 2.5;
  options.across_scale = 2;
  const PriorGate built(options, priors);
  reshaped.SetShape(2.5, 2);
  EXPECT_DOUBLE_EQ(reshaped.Summary().gate_spacings, 2.5);
  EXPECT_DOUBLE_EQ(reshaped.Summary().across_scale, 2);
  for (const int query : {0, 13, 25, 59}) {
    EXPECT_DOUBLE_EQ(reshaped.Radius(query), built.Radius(query));
    EXPECT_DOUBLE_EQ(reshaped.FootprintDistance(query, 30),
                     built.FootprintDistance(query, 30));
    const auto ranked = AllBut(query, 60);
    EXPECT_EQ(Ids(reshaped.Filter(query, ranked)), Ids(built.Filter(query, ranked)));
    EXPECT_EQ(reshaped.Choose(query, ranked, 6), built.Choose(query, ranked, 6));
  }
}

TEST(PriorGate, TrackRunsThroughBothNeighboursInsideAStripToTheNearestAtItsEnd) {
  // A strip along x whose middle fix is 2 m off the line (GPS noise), and a
  // second strip 30 m away.
  std::vector<PositionPrior> priors = {
      Eigen::Vector3d(0, 0, 50), Eigen::Vector3d(10, 2, 50), Eigen::Vector3d(20, 0, 50),
      Eigen::Vector3d(0, 30, 50), Eigen::Vector3d(10, 30, 50), Eigen::Vector3d(20, 30, 50)};
  const PriorGate gate(PriorOptions(), priors);
  // Inside: the line through (0, 0) and (20, 0), not the noisy step to one.
  EXPECT_NEAR(std::abs(gate.Track(1).x()), 1, 1e-12);
  EXPECT_NEAR(gate.Track(1).y(), 0, 1e-12);
  // At the end: towards the nearest, (10, 2).
  const Eigen::Vector2d to_nearest = Eigen::Vector2d(10, 2).normalized();
  EXPECT_NEAR(std::abs(gate.Track(0).dot(to_nearest)), 1, 1e-12);
}

// A rig: stations 15 m apart, 5 cameras each (ids 5 * station + camera).
std::vector<PositionPrior> Rig(int stations) {
  std::vector<PositionPrior> priors;
  for (int station = 0; station < stations; ++station) {
    for (int camera = 0; camera < 5; ++camera) {
      priors.emplace_back(Eigen::Vector3d(station * 15.0, 0, 100));
    }
  }
  return priors;
}

TEST(PriorGate, RigCamerasAreUsableButChosenByTheirDescriptorsAlone) {
  const PriorGate gate(PriorOptions(), Rig(10));
  EXPECT_EQ(gate.Summary().num_shared, 0);
  EXPECT_EQ(gate.Summary().num_rig, 50);
  EXPECT_EQ(gate.Summary().num_usable, 50);
  EXPECT_TRUE(gate.Active());
  EXPECT_DOUBLE_EQ(gate.Summary().median_spacing, 15);
  // An oblique camera's ground lies far from its position: no veto, no
  // distance-ranked floor, the paper's cut as it is.
  EXPECT_FALSE(gate.Gated(0));
  EXPECT_EQ(gate.Filter(0, AllBut(0, 50)).size(), 49u);
  EXPECT_EQ(gate.Choose(0, AllBut(0, 50), 3), (std::vector<int>{1, 2, 3}));
}

TEST(PriorGate, AnImageAloneAtItsPositionIsGatedBesideARig) {
  auto priors = Rig(6);                                // ids 0..29
  priors.emplace_back(Eigen::Vector3d(7.5, 40, 100));  // id 30, single camera
  PriorOptions options;
  options.gate_spacings = 5;  // wide enough to reach the rig's positions
  const PriorGate gate(options, priors);
  EXPECT_TRUE(gate.Gated(30));
  EXPECT_FALSE(gate.Gated(0));
  // It passes rig cameras by their position like any other image.
  const auto kept = Ids(gate.Filter(30, AllBut(30, 31)));
  EXPECT_FALSE(kept.empty());
  for (const int id : kept) {
    EXPECT_LE((priors[id]->head<2>() - priors[30]->head<2>()).norm(),
              gate.Radius(30));
  }
}

TEST(PriorGate, MissingSharedAndOutlyingPriorsAreNotUsedAndFallBack) {
  auto priors = Grid(10, 3, 10, 20);  // images 0..29
  priors[3] = std::nullopt;
  priors[4] = Eigen::Vector3d::Constant(std::nan(""));  // COLMAP's NULL
  priors[5] = Eigen::Vector3d(1e5, 1e5, 50);  // 100 km off
  for (int i = 0; i < 12; ++i) priors.emplace_back(Eigen::Vector3d(7, 7, 7));
  const PriorGate gate(PriorOptions(), priors);
  const PriorGateSummary& summary = gate.Summary();
  EXPECT_EQ(summary.num_images, 42);
  EXPECT_EQ(summary.num_missing, 2);
  EXPECT_EQ(summary.num_shared, 12);
  EXPECT_EQ(summary.num_outliers, 1);
  EXPECT_EQ(summary.num_usable, 27);
  EXPECT_TRUE(gate.Active());  // 27 of 42 >= half
  for (const int unusable : {3, 4, 5, 30, 41}) {
    EXPECT_FALSE(gate.Usable(unusable));
    // An image without a usable prior keeps every neighbour ...
    EXPECT_EQ(gate.Filter(unusable, AllBut(unusable, 42)).size(), 41u);
    // ... and no gated image keeps it.
    const auto kept = Ids(gate.Filter(0, AllBut(0, 42)));
    EXPECT_EQ(std::count(kept.begin(), kept.end(), unusable), 0);
  }
}

TEST(PriorGate, AutoNeedsHalfTheImagesOnTakesWhatThereIsOffNever) {
  auto priors = Grid(10, 1, 10, 20);
  priors.resize(25, std::nullopt);  // 10 of 25 with a prior
  PriorOptions options;
  EXPECT_FALSE(PriorGate(options, priors).Active());
  options.use = PriorUse::kOn;
  EXPECT_TRUE(PriorGate(options, priors).Active());
  options.use = PriorUse::kOff;
  EXPECT_FALSE(PriorGate(options, priors).Active());
  // An inactive gate passes everything through.
  EXPECT_EQ(PriorGate(options, priors).Filter(0, AllBut(0, 25)).size(), 24u);
  options.use = PriorUse::kOn;
  const std::vector<PositionPrior> one = {Eigen::Vector3d(1, 2, 3)};
  EXPECT_FALSE(PriorGate(options, one).Active());
}

TEST(PriorGate, ChooseKeepsTheCutThatPassesAndTheBestByRankSum) {
  auto priors = Grid(20, 1, 10, 20);  // a strip, 10 m apart: radius 60 m
  priors[19] = Eigen::Vector3d(100 + 10 * 19, 100, 50);
  PriorOptions options;
  options.gate_spacings = 6;
  options.min_pairs = 3;
  const PriorGate gate(options, priors);
  // The descriptor ranks far image 19 first (repetitive ground) and image 1,
  // the nearest, only third.
  std::vector<Neighbor> ranked;
  for (const int id : {19, 6, 1, 5, 2, 3, 4, 7, 8}) {
    ranked.push_back({id, static_cast<float>(ranked.size())});
  }
  // The cut (2) keeps 19 and 6; the gate vetoes 19. Rank sums (VLAD + distance
  // rank among those that pass): 1: 1 + 0, 2: 3 + 1, 6: 0 + 5, 5: 2 + 4, ...
  EXPECT_EQ(gate.Choose(0, ranked, 2), (std::vector<int>{6, 1, 2}));
  // Without a usable prior the query keeps the paper's cut as it is.
  auto without = priors;
  without[0] = std::nullopt;
  EXPECT_EQ(PriorGate(options, without).Choose(0, ranked, 2),
            (std::vector<int>{19, 6}));
}

TEST(PriorGate, FloorIsAtMostTheShareOfThoseThatPass) {
  const auto priors = Grid(30, 1, 10, 20);  // a strip, 10 m apart
  PriorOptions options;
  options.gate_spacings = 5.5;  // 55 m: 5 images on either side pass
  options.min_pairs = 15;
  std::vector<Neighbor> ranked;  // the descriptor ranks by distance
  for (int id = 1; id < 30; ++id) {
    ranked.push_back({id, static_cast<float>(id)});
  }
  options.line_min_pairs_share = 1;  // the share alone, not the line's
  // Every one of the 5 that pass (image 0 is at the end of the strip).
  options.min_pairs_share = 1;
  EXPECT_EQ(PriorGate(options, priors).Choose(0, ranked, 0).size(), 5u);
  options.min_pairs_share = 0.5;  // ceil(0.5 * 5) = 3, the nearest
  EXPECT_EQ(PriorGate(options, priors).Choose(0, ranked, 0),
            (std::vector<int>{1, 2, 3}));
  // The cut is kept whole, however few the share leaves.
  EXPECT_EQ(PriorGate(options, priors).Choose(0, ranked, 4).size(), 4u);
}

TEST(PriorGate, FloorOfAWholeShareDoesNotRoundUp) {
  const auto priors = Grid(30, 1, 10, 20);  // a strip, 10 m apart
  PriorOptions options;
  options.gate_spacings = 25.5;  // 255 m: images 1 .. 25 pass
  options.min_pairs = 15;
  options.min_pairs_share = 0.28;  // 0.28 * 25 is 7.000000000000001
  std::vector<Neighbor> ranked;
  for (int id = 1; id < 30; ++id) {
    ranked.push_back({id, static_cast<float>(id)});
  }
  EXPECT_EQ(PriorGate(options, priors).Choose(0, ranked, 0).size(), 7u);
}

TEST(PriorGate, OneStripIsALineABlockAndTwoStripsAreNot) {
  PriorOptions options;
  std::vector<PositionPrior> strip;  // 24 m apart, +-5 m of noise across
  for (int i = 0; i < 30; ++i) {
    strip.emplace_back(Eigen::Vector3d(24.0 * i, 5.0 * std::sin(7.0 * i), 50));
  }
  const PriorGate on_strip(options, strip);
  for (int i = 0; i < 30; ++i) EXPECT_TRUE(on_strip.OnLine(i)) << i;
  EXPECT_EQ(on_strip.Summary().num_on_line, 30);
  const PriorGate block(options, Grid(12, 3, 10, 20));
  for (int i = 0; i < 36; ++i) EXPECT_FALSE(block.OnLine(i)) << i;  // corners too
  EXPECT_EQ(block.Summary().num_on_line, 0);
  const PriorGate two_strips(options, Grid(30, 2, 10, 35));
  for (int i = 0; i < 60; ++i) EXPECT_FALSE(two_strips.OnLine(i)) << i;
}

TEST(PriorGate, FloorOnALineIsTheLineShare) {
  const auto priors = Grid(30, 1, 10, 20);  // a strip, 10 m apart
  PriorOptions options;
  options.gate_spacings = 5.5;  // 55 m: 5 on either side pass
  options.min_pairs = 15;
  std::vector<Neighbor> ranked;
  for (int id = 0; id < 30; ++id) {
    if (id != 15) ranked.push_back({id, static_cast<float>(std::abs(id - 15))});
  }
  std::stable_sort(ranked.begin(), ranked.end(),  // the descriptor's order
                   [](const Neighbor& a, const Neighbor& b) {
                     return a.distance < b.distance;
                   });
  // 10 pass; ceil(0.55 * 10) = 6, the nearest three on either side.
  const PriorGate gate(options, priors);
  ASSERT_TRUE(gate.OnLine(15));
  std::vector<int> chosen = gate.Choose(15, ranked, 0);
  std::sort(chosen.begin(), chosen.end());
  EXPECT_EQ(chosen, (std::vector<int>{12, 13, 14, 16, 17, 18}));
  // The general share still applies where it is smaller.
  options.min_pairs_share = 0.3;
  EXPECT_EQ(PriorGate(options, priors).Choose(15, ranked, 0).size(), 3u);
  // 1: every one that passes, as before the line rule.
  options.min_pairs_share = 1;
  options.line_min_pairs_share = 1;
  EXPECT_EQ(PriorGate(options, priors).Choose(15, ranked, 0).size(), 10u);
}

TEST(PriorOptions, CheckRejectsOutOfRangeValues) {
  PriorOptions options;
  EXPECT_TRUE(options.Check());
  for (auto breaks : std::vector<void (*)(PriorOptions*)>{
           [](PriorOptions* o) { o->gate_spacings = 0; },
           [](PriorOptions* o) { o->across_scale = 0.5; },
           [](PriorOptions* o) { o->min_pairs = -1; },
           [](PriorOptions* o) { o->min_pairs_share = 0; },
           [](PriorOptions* o) { o->min_pairs_share = 1.5; },
           [](PriorOptions* o) { o->line_min_pairs_share = 0; },
           [](PriorOptions* o) { o->line_min_pairs_share = 1.1; },
           [](PriorOptions* o) { o->spacing_neighbors = 0; },
           [](PriorOptions* o) { o->outlier_spacings = 1; },
           [](PriorOptions* o) { o->max_images_per_position = 0; }}) {
    PriorOptions bad;
    breaks(&bad);
    EXPECT_FALSE(bad.Check());
  }
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
