#include "colmap_ext/matching/exact_matcher.h"

#include <functional>
#include <set>

#include <gtest/gtest.h>

#include "colmap_ext/matching/colmap_matcher.h"
#include "colmap_ext/database/test_databases.h"

namespace colmap_ext {
namespace {

const retrieval::ImageIdPairs kPairs = {{1, 2}, {1, 3}, {2, 3}};

struct Stored {
  // As stored, and what COLMAP's exact brute-force matcher finds.
  std::set<std::pair<uint32_t, uint32_t>> matches, brute_force, inliers;
  int config = 0;
  Eigen::Vector4d qvec;
};

std::set<std::pair<uint32_t, uint32_t>> AsSet(const colmap::FeatureMatches& m) {
  std::set<std::pair<uint32_t, uint32_t>> set;
  for (const auto& match : m) set.emplace(match.point2D_idx1, match.point2D_idx2);
  return set;
}

// What `type` stores for kPairs on a fresh noisy database. COLMAP's matcher
// is given COLMAP's exact brute-force matches to verify (what it does with
// stored matches that lack a geometry): its FLANN search is approximate, so
// this is the reference for the exact matching plus COLMAP's verification.
std::vector<Stored> MatchWith(const DescriptorMatcherType type,
                              const colmap::SiftMatchingOptions& options,
                              const std::string& name) {
  const std::string path = test::MakeNoisyDatabase(name);
  colmap::Database db(path);
  std::vector<colmap::FeatureMatches> brute_force(kPairs.size());
  for (size_t k = 0; k < kPairs.size(); ++k) {
    const auto& [a, b] = kPairs[k];
    colmap::MatchSiftFeaturesCPUBruteForce(options, db.ReadDescriptors(a),
                                           db.ReadDescriptors(b), &brute_force[k]);
    if (type == DescriptorMatcherType::kColmap) db.WriteMatches(a, b, brute_force[k]);
    if (brute_force[k].size() < static_cast<size_t>(options.min_num_inliers)) {
      brute_force[k].clear();  // as COLMAP stores them
    }
  }
  BlockMatcherOptions matcher;
  matcher.type = type;
  MakeBlockMatcher(options, matcher, &db)->MatchInOneTransaction(kPairs);
  std::vector<Stored> stored;
  for (size_t k = 0; k < kPairs.size(); ++k) {
    const auto& [a, b] = kPairs[k];
    EXPECT_TRUE(db.ExistsMatches(a, b) && db.ExistsInlierMatches(a, b));
    const colmap::TwoViewGeometry geometry = db.ReadTwoViewGeometry(a, b);
    stored.push_back({AsSet(db.ReadMatches(a, b)), AsSet(brute_force[k]),
                      AsSet(geometry.inlier_matches), geometry.config,
                      geometry.qvec});
  }
  return stored;
}

// One SiftMatching setting away from the defaults.
struct OptionCase {
  std::string name;
  std::function<void(colmap::SiftMatchingOptions*)> set;
  bool changes_result;  // on this database, against the defaults
};

class ExactMatcherOption : public ::testing::TestWithParam<OptionCase> {};

// Under each setting our matcher stores COLMAP's exact (brute-force)
// matches and the geometry COLMAP's verifier finds for them (same kind, same
// relative pose or none; RANSAC's samples differ, as ours are seeded by the
// pair, and inlier counts are within 20 %: 79 against 95 with planar_scene,
// whose homography RANSAC varies most on this noisy database); and the
// setting changes what is stored (matches, geometry kind, relative pose,
// inlier count by > 3 %) where the case says so: a test that fails if an
// option is dropped.
TEST_P(ExactMatcherOption, StoresWhatColmapStores) {
  const OptionCase& c = GetParam();
  colmap::SiftMatchingOptions options = test::CpuMatchingOptions();
  const std::vector<Stored> defaults =
      MatchWith(DescriptorMatcherType::kExact, options, "exact_default_" + c.name);
  c.set(&options);
  const std::vector<Stored> colmap =
      MatchWith(DescriptorMatcherType::kColmap, options, "colmap_" + c.name);
  const std::vector<Stored> ours =
      MatchWith(DescriptorMatcherType::kExact, options, "exact_" + c.name);
  bool changed = false;
  for (size_t k = 0; k < kPairs.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(ours[k].matches, ours[k].brute_force);
    EXPECT_EQ(colmap[k].matches, ours[k].brute_force);
    EXPECT_EQ(ours[k].config, colmap[k].config);
    const double n = colmap[k].inliers.size();
    EXPECT_NEAR(ours[k].inliers.size(), n, 0.2 * n + 1);
    EXPECT_EQ(ours[k].qvec.isApprox(Eigen::Vector4d(1, 0, 0, 0)),
              colmap[k].qvec.isApprox(Eigen::Vector4d(1, 0, 0, 0)));
    changed |= ours[k].matches != defaults[k].matches ||
               ours[k].config != defaults[k].config ||
               std::abs(static_cast<double>(ours[k].inliers.size()) -
                        defaults[k].inliers.size()) >
                   0.03 * defaults[k].inliers.size() ||
               !ours[k].qvec.isApprox(defaults[k].qvec);
  }
  EXPECT_EQ(changed, c.changes_result);
}

INSTANTIATE_TEST_SUITE_P(
    SiftMatching, ExactMatcherOption,
    ::testing::Values(
        OptionCase{"defaults", [](colmap::SiftMatchingOptions*) {}, false},
        OptionCase{"max_ratio", [](auto* o) { o->max_ratio = 0.6; }, true},
        OptionCase{"max_distance", [](auto* o) { o->max_distance = 0.35; }, true},
        OptionCase{"cross_check", [](auto* o) { o->cross_check = false; }, true},
        OptionCase{"max_error", [](auto* o) { o->max_error = 0.7; }, true},
        OptionCase{"min_num_inliers", [](auto* o) { o->min_num_inliers = 500; }, true},
        OptionCase{"guided_matching", [](auto* o) { o->guided_matching = true; }, true},
        OptionCase{"compute_relative_pose",
                   [](auto* o) { o->compute_relative_pose = true; }, true},
        OptionCase{"planar_scene", [](auto* o) { o->planar_scene = true; }, true},
        OptionCase{"multiple_models", [](auto* o) { o->multiple_models = true; }, true},
        OptionCase{"threads", [](auto* o) { o->num_threads = 2; }, false}),
    [](const auto& info) { return info.param.name; });

// A pair's geometry does not depend on which pairs were verified before it
// or on how many threads: a rerun, or an MPI rank, stores what one process
// stores (the expansion ranks its candidates by these inliers; retrieval/expansion_pairs.h).
TEST(ExactMatcher, VerificationIsAFunctionOfThePair) {
  const auto stored = [](const std::string& name, const int num_threads,
                         const std::vector<retrieval::ImageIdPairs>& calls) {
    const std::string path = test::MakeNoisyDatabase(name);
    colmap::Database db(path);
    colmap::SiftMatchingOptions options = test::CpuMatchingOptions();
    options.num_threads = num_threads;
    const auto matcher = MakeBlockMatcher(options, BlockMatcherOptions(), &db);
    for (const auto& pairs : calls) matcher->MatchInOneTransaction(pairs);
    std::vector<std::set<std::pair<uint32_t, uint32_t>>> inliers;
    for (const auto& [a, b] : kPairs) {
      inliers.push_back(AsSet(db.ReadTwoViewGeometry(a, b).inlier_matches));
    }
    return inliers;
  };
  const auto together = stored("exact_together", 1, {kPairs});
  const auto apart = stored("exact_apart", 2, {{{2, 3}}, {{1, 3}}, {{1, 2}}});
  const auto reversed = stored("exact_reversed", 2, {{{2, 3}, {1, 3}, {1, 2}}});
  ASSERT_FALSE(together[0].empty());
  EXPECT_EQ(apart, together);
  EXPECT_EQ(reversed, together);
}

// A pair with matches but no geometry (a run killed between the two writes of
// an older tool) is verified from its stored matches, as COLMAP does.
TEST(ExactMatcher, VerifiesStoredMatchesWithoutGeometry) {
  const std::string path = test::MakeNoisyDatabase("exact_partial");
  colmap::Database db(path);
  const colmap::FeatureMatches kept = {{0, 0}, {5, 5}};
  db.WriteMatches(1, 2, kept);
  BlockMatcherOptions matcher;
  MakeBlockMatcher(test::CpuMatchingOptions(), matcher, &db)
      ->MatchInOneTransaction({{1, 2}, {1, 2}, {3, 3}});
  // Two matches are below min_num_inliers: stored empty, as COLMAP does.
  EXPECT_TRUE(db.ReadMatches(1, 2).empty());
  EXPECT_TRUE(db.ExistsInlierMatches(1, 2));
  EXPECT_TRUE(db.ExistsMatches(1, 2));
  EXPECT_FALSE(db.ExistsMatches(3, 3));
}

}  // namespace
}  // namespace colmap_ext
