#include "colmap_ext/matching/exact_matcher.h"

#include <omp.h>

#include <algorithm>
#include <future>
#include <unordered_set>

#include "feature/utils.h"
#include "util/random.h"

namespace colmap_ext {

struct ExactMatcher::PairResult {
  MatchedPair pair;
  bool verify_only = false;  // matches existed without a geometry
};

retrieval::DescriptorMatchingOptions DescriptorOptions(
    const colmap::SiftMatchingOptions& options) {
  retrieval::DescriptorMatchingOptions matching;
  matching.max_ratio = static_cast<float>(options.max_ratio);
  matching.max_distance = static_cast<float>(options.max_distance);
  matching.cross_check = options.cross_check;
  return matching;
}

colmap::TwoViewGeometry::Options TwoViewGeometryOptions(
    const colmap::SiftMatchingOptions& options) {
  colmap::TwoViewGeometry::Options geometry;
  geometry.min_num_inliers = static_cast<size_t>(options.min_num_inliers);
  geometry.ransac_options.max_error = options.max_error;
  geometry.ransac_options.confidence = options.confidence;
  geometry.ransac_options.min_num_trials =
      static_cast<size_t>(options.min_num_trials);
  geometry.ransac_options.max_num_trials =
      static_cast<size_t>(options.max_num_trials);
  geometry.ransac_options.min_inlier_ratio = options.min_inlier_ratio;
  geometry.force_H_use = options.planar_scene;
  geometry.compute_relative_pose = options.compute_relative_pose;
  return geometry;
}

ExactMatcher::ExactMatcher(const colmap::SiftMatchingOptions& options,
                           const int cache_size, colmap::Database* database)
    : options_(options),
      matching_options_(DescriptorOptions(options)),
      geometry_options_(TwoViewGeometryOptions(options)),
      database_(database),
      cache_(static_cast<size_t>(cache_size),
             [this](const colmap::image_t image_id) {
               auto features = std::make_shared<Features>();
               const colmap::Image image = database_->ReadImage(image_id);
               features->camera = database_->ReadCamera(image.CameraId());
               features->keypoints = database_->ReadKeypoints(image_id);
               features->points =
                   colmap::FeatureKeypointsToPointsVector(features->keypoints);
               features->raw_descriptors = database_->ReadDescriptors(image_id);
               features->descriptors.emplace(features->raw_descriptors);
               if (!options_.guided_matching) {
                 features->keypoints = {};
                 features->raw_descriptors.resize(0, 0);
               }
               return std::shared_ptr<const Features>(std::move(features));
             }),
      pool_(colmap::GetEffectiveNumThreads(options.num_threads)) {
  CHECK(options_.Check());
  CHECK_GT(cache_size, 0);
}

std::shared_ptr<const ExactMatcher::Features> ExactMatcher::Get(
    const colmap::image_t image_id) {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  return cache_.Get(image_id);
}

// As COLMAP's matcher, verifier and guided matcher threads do in turn.
void ExactMatcher::MatchAndVerify(const bool verify_only, MatchedPair* pair) {
  // One pair per thread: BLAS must not start threads of its own.
  omp_set_num_threads(1);
  const auto features1 = Get(pair->image_id1);
  const auto features2 = Get(pair->image_id2);
  if (!verify_only) {
    for (const auto& [i1, i2] : retrieval::MatchDescriptorsExact(
             matching_options_, *features1->descriptors, *features2->descriptors)) {
      pair->matches.emplace_back(i1, i2);
    }
  }
  const size_t min_num_inliers = static_cast<size_t>(options_.min_num_inliers);
  if (pair->matches.size() < min_num_inliers) return;
  // RANSAC draws from this thread's generator: seeded by the pair, its
  // geometry is the same on any thread, rank or rerun, whatever the thread
  // verified before (COLMAP's verifier threads continue one sequence).
  const colmap::image_pair_t pair_id =
      colmap::Database::ImagePairToPairId(pair->image_id1, pair->image_id2);
  colmap::SetPRNGSeed(static_cast<unsigned>(pair_id ^ (pair_id >> 32)));
  if (options_.multiple_models) {
    pair->geometry.EstimateMultiple(features1->camera, features1->points,
                                    features2->camera, features2->points,
                                    pair->matches, geometry_options_);
  } else {
    pair->geometry.Estimate(features1->camera, features1->points,
                            features2->camera, features2->points, pair->matches,
                            geometry_options_);
  }
  if (options_.guided_matching &&
      pair->geometry.inlier_matches.size() >= min_num_inliers) {
    colmap::MatchGuidedSiftFeaturesCPU(
        options_, features1->keypoints, features2->keypoints,
        features1->raw_descriptors, features2->raw_descriptors, &pair->geometry);
  }
}

void ExactMatcher::MatchInOneTransaction(const retrieval::ImageIdPairs& pairs) {
  // Which pairs to do, as SiftFeatureMatcher::Match decides.
  std::vector<PairResult> results;
  std::unordered_set<colmap::image_pair_t> seen;
  for (const auto& [image_id1, image_id2] : pairs) {
    if (image_id1 == image_id2 ||
        !seen.insert(colmap::Database::ImagePairToPairId(image_id1, image_id2))
             .second) {
      continue;
    }
    const bool has_matches = database_->ExistsMatches(image_id1, image_id2);
    const bool has_geometry = database_->ExistsInlierMatches(image_id1, image_id2);
    if (has_matches && has_geometry) continue;
    PairResult result;
    result.pair.image_id1 = image_id1;
    result.pair.image_id2 = image_id2;
    if (has_matches) {
      result.verify_only = true;
      result.pair.matches = database_->ReadMatches(image_id1, image_id2);
    }
    results.push_back(std::move(result));
  }
  // An image's pairs one after another, so its features stay cached.
  std::sort(results.begin(), results.end(), [](const auto& a, const auto& b) {
    return std::minmax(a.pair.image_id1, a.pair.image_id2) <
           std::minmax(b.pair.image_id1, b.pair.image_id2);
  });
  std::vector<std::future<void>> tasks;
  for (PairResult& result : results) {
    tasks.push_back(pool_.AddTask(
        [this, &result] { MatchAndVerify(result.verify_only, &result.pair); }));
  }
  // Every task ends before `results` can go; then the first failure is
  // rethrown.
  for (auto& task : tasks) task.wait();
  for (auto& task : tasks) task.get();

  // What COLMAP stores of a pair below min_num_inliers: empty rows.
  const size_t min_num_inliers = static_cast<size_t>(options_.min_num_inliers);
  std::vector<MatchedPair> matched;
  for (PairResult& result : results) {
    MatchedPair& pair = result.pair;
    if (pair.matches.size() < min_num_inliers) pair.matches = {};
    if (pair.geometry.inlier_matches.size() < min_num_inliers) {
      pair.geometry = colmap::TwoViewGeometry();
    }
    matched.push_back(std::move(pair));
  }
  colmap::DatabaseTransaction transaction(database_);
  WriteMatchedPairs(matched, database_);
}

}  // namespace colmap_ext
