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

// Which neighbours of `query` (all others, in id order) are vetoed.
std::vector<int> VetoedOf(const PriorGate& gate, int query, int n) {
  std::vector<int> ids;
  for (int i = 0; i < n; ++i) {
    if (i != query && gate.Vetoed(query, i)) ids.push_back(i);
  }
  return ids;
}

TEST(PriorGate, VetoesOnlyBeyondVetoSpacingsOfTheLocalSpacing) {
  const auto priors = Grid(40, 1, 10, 20);  // a strip, 10 m apart, 390 m long
  const PriorGate gate(PriorOptions(), priors);
  EXPECT_TRUE(gate.Active());
  EXPECT_EQ(gate.Summary().num_usable, 40);
  EXPECT_DOUBLE_EQ(gate.Summary().median_spacing, 10);
  EXPECT_DOUBLE_EQ(gate.Spacing(0), 10);
  // 30 spacings: 300 m; image 30 at exactly 300 m stays.
  std::vector<int> far(9);
  std::iota(far.begin(), far.end(), 31);
  EXPECT_EQ(VetoedOf(gate, 0, 40), far);
  EXPECT_TRUE(VetoedOf(gate, 20, 40).empty());
  // The veto is symmetric (the larger spacing of the two).
  EXPECT_TRUE(gate.Vetoed(39, 0));
}

TEST(PriorGate, EachFlightGetsItsOwnSpacingAndTheVetoTheLarger) {
  auto priors = Grid(10, 2, 10, 20);           // low flight, 10 m spacing
  const auto high = Grid(10, 2, 40, 80, 400);  // high flight, 40 m, from x 400
  priors.insert(priors.end(), high.begin(), high.end());
  const PriorGate gate(PriorOptions(), priors);
  EXPECT_DOUBLE_EQ(gate.Spacing(0), 10);
  EXPECT_DOUBLE_EQ(gate.Spacing(39), 40);
  // Low image 0 and the high flight's last image, 760 m apart: within 30 x
  // 40 m, not within 30 x 10 m; the larger spacing decides.
  EXPECT_FALSE(gate.Vetoed(0, 39));
  EXPECT_FALSE(gate.Vetoed(39, 0));
  // Within the low flight its own spacing decides: 300 m.
  EXPECT_FALSE(gate.Vetoed(0, 19));
  const auto strip = Grid(40, 1, 10, 20);
  EXPECT_TRUE(PriorGate(PriorOptions(), strip).Vetoed(0, 31));
}

TEST(PriorGate, ChooseKeepsTheCutLessVetoesAndAddsNothing) {
  const auto priors = Grid(40, 1, 10, 20);  // a strip, 10 m apart
  const PriorGate gate(PriorOptions(), priors);
  // The descriptor ranks far image 35 first (repetitive ground) and image 1,
  // the nearest, only third.
  std::vector<Neighbor> ranked;
  for (const int id : {35, 6, 1, 5, 2, 3, 4, 7, 8}) {
    ranked.push_back({id, static_cast<float>(ranked.size())});
  }
  // The cut (2) keeps 35 and 6; the veto drops 35 (350 m) and nothing takes
  // its place, however short the cut.
  EXPECT_EQ(gate.Choose(0, ranked, 2), (std::vector<int>{6}));
  // Far pairs that can overlap stay (6 and 5: 60 m, 50 m), in rank order.
  EXPECT_EQ(gate.Choose(0, ranked, 4), (std::vector<int>{6, 1, 5}));
  // Every pair is one of the cut's: never more than without priors.
  for (int cut = 0; cut <= 9; ++cut) {
    const std::vector<int> chosen = gate.Choose(0, ranked, cut);
    std::vector<int> first(cut);
    for (int k = 0; k < cut; ++k) first[k] = ranked[k].id;
    for (const int id : chosen) {
      EXPECT_NE(std::find(first.begin(), first.end(), id), first.end()) << cut;
    }
    EXPECT_EQ(chosen.size(), cut - (cut >= 1 ? 1u : 0u)) << cut;  // less 35
  }
  // Without a usable prior the query keeps the paper's cut as it is.
  auto without = priors;
  without[0] = std::nullopt;
  EXPECT_EQ(PriorGate(PriorOptions(), without).Choose(0, ranked, 2),
            (std::vector<int>{35, 6}));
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
  // distance-ranked top-up, the paper's cut as it is.
  EXPECT_FALSE(gate.Gated(0));
  EXPECT_TRUE(VetoedOf(gate, 0, 50).empty());
  EXPECT_EQ(gate.Choose(0, AllBut(0, 50), 3), (std::vector<int>{1, 2, 3}));
}

TEST(PriorGate, AnImageAloneAtItsPositionIsGatedBesideARig) {
  auto priors = Rig(6);                                // ids 0..29
  priors.emplace_back(Eigen::Vector3d(7.5, 20, 100));  // id 30, single camera
  const PriorGate gate(PriorOptions(), priors);
  EXPECT_TRUE(gate.Gated(30));
  EXPECT_FALSE(gate.Gated(0));
  // Its veto applies to rig cameras like any other image's: at 30 x 15 m
  // none of these 6 stations is beyond it, so it keeps its cut.
  EXPECT_EQ(gate.Choose(30, AllBut(30, 31), 4), (std::vector<int>{0, 1, 2, 3}));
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
    // An image without a usable prior keeps its cut ...
    EXPECT_EQ(gate.Choose(unusable, AllBut(unusable, 42), 7).size(), 7u);
    // ... and is never vetoed (nothing says it cannot overlap).
    EXPECT_FALSE(gate.Vetoed(0, unusable));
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
  // An inactive gate keeps the cut.
  EXPECT_EQ(PriorGate(options, priors).Choose(0, AllBut(0, 25), 4),
            (std::vector<int>{1, 2, 3, 4}));
  options.use = PriorUse::kOn;
  const std::vector<PositionPrior> one = {Eigen::Vector3d(1, 2, 3)};
  EXPECT_FALSE(PriorGate(options, one).Active());
}

TEST(PriorOptions, CheckRejectsOutOfRangeValues) {
  PriorOptions options;
  EXPECT_TRUE(options.Check());
  for (auto breaks : std::vector<void (*)(PriorOptions*)>{
           [](PriorOptions* o) { o->veto_spacings = 1; },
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
