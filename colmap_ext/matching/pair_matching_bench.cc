// Where a retrieved pair's matching time goes, on one thread, for the pairs
// of a list on a features-only COLMAP database: reading keypoints and
// descriptors, COLMAP 3.8's FLANN matching (MatchSiftFeaturesCPU, the stock
// CPU path), our exact BLAS matching (retrieval/descriptor_matching.h), and
// COLMAP's two-view geometry verification of our matches. Also how the two
// matchers' results compare, and optionally (--brute_force, slow) whether
// ours equals COLMAP's exact brute-force matcher on every pair.
//
// usage: pair_matching_bench DATABASE PAIRS_FILE [MAX_PAIRS] [--brute_force]
//        (PAIRS_FILE: "name1 name2" per line, as matches_importer reads)
// env:   TILE_ROWS1, TILE_ROWS2 the exact matcher's tile (its defaults),
//        KERNEL int8 or float (default: int8 where the CPU has AVX-512 VNNI)
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <string>

#include "base/database.h"
#include "colmap_ext/matching/exact_matcher.h"
#include "estimators/two_view_geometry.h"
#include "feature/sift.h"
#include "feature/utils.h"
#include "retrieval/descriptor_matching.h"

namespace {

using colmap_ext::retrieval::MatchableDescriptors;
using colmap_ext::retrieval::SimilarityKernel;
using Clock = std::chrono::steady_clock;
double Seconds(const Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: pair_matching_bench DATABASE PAIRS_FILE [MAX_PAIRS] "
                 "[--brute_force]\n");
    return EXIT_FAILURE;
  }
  const bool brute_force = std::strcmp(argv[argc - 1], "--brute_force") == 0;
  if (brute_force) --argc;
  const size_t max_pairs = argc > 3 ? std::stoul(argv[3]) : SIZE_MAX;
  omp_set_num_threads(1);
  colmap::Database database(argv[1]);
  std::ifstream pairs_file(argv[2]);
  std::string name1, name2;
  const colmap::SiftMatchingOptions options;
  colmap_ext::retrieval::DescriptorMatchingOptions exact;
  exact.max_ratio = static_cast<float>(options.max_ratio);
  exact.max_distance = static_cast<float>(options.max_distance);
  exact.cross_check = options.cross_check;
  SimilarityKernel kernel = SimilarityKernel::kAuto;
  if (const char* name = std::getenv("KERNEL")) {
    kernel = std::string(name) == "float" ? SimilarityKernel::kFloat
                                          : SimilarityKernel::kInt8;
  }
  std::string kernel_name = "float";
  if (const char* rows1 = std::getenv("TILE_ROWS1")) exact.tile_rows1 = std::atoi(rows1);
  if (const char* rows2 = std::getenv("TILE_ROWS2")) exact.tile_rows2 = std::atoi(rows2);

  double t_read = 0, t_cast = 0, t_flann = 0, t_exact = 0, t_verify = 0,
         t_brute = 0;
  size_t num_pairs = 0, num_flann = 0, num_exact = 0, num_common = 0,
         num_brute_equal = 0, num_features = 0;
  while (num_pairs < max_pairs && pairs_file >> name1 >> name2) {
    const colmap::Image image1 = database.ReadImageWithName(name1);
    const colmap::Image image2 = database.ReadImageWithName(name2);
    auto start = Clock::now();
    const colmap::FeatureKeypoints keypoints1 = database.ReadKeypoints(image1.ImageId());
    const colmap::FeatureKeypoints keypoints2 = database.ReadKeypoints(image2.ImageId());
    const colmap::FeatureDescriptors descriptors1 =
        database.ReadDescriptors(image1.ImageId());
    const colmap::FeatureDescriptors descriptors2 =
        database.ReadDescriptors(image2.ImageId());
    t_read += Seconds(start);
    num_features += descriptors1.rows() + descriptors2.rows();

    start = Clock::now();
    colmap::FeatureMatches flann;
    colmap::MatchSiftFeaturesCPU(options, descriptors1, descriptors2, &flann);
    t_flann += Seconds(start);

    start = Clock::now();
    const MatchableDescriptors prepared1(descriptors1, kernel);
    const MatchableDescriptors prepared2(descriptors2, kernel);
    t_cast += Seconds(start);
    start = Clock::now();
    const auto ours = colmap_ext::retrieval::MatchDescriptorsExact(exact, prepared1, prepared2);
    t_exact += Seconds(start);
    if (prepared1.Kernel() == SimilarityKernel::kInt8) kernel_name = "int8";

    std::set<std::pair<int, int>> flann_set;
    for (const auto& m : flann) flann_set.emplace(m.point2D_idx1, m.point2D_idx2);
    colmap::FeatureMatches matches;
    for (const auto& [i1, i2] : ours) {
      num_common += flann_set.count({i1, i2});
      matches.emplace_back(i1, i2);
    }
    num_flann += flann.size();
    num_exact += ours.size();

    if (brute_force) {
      start = Clock::now();
      colmap::FeatureMatches reference;
      colmap::MatchSiftFeaturesCPUBruteForce(options, descriptors1, descriptors2,
                                             &reference);
      t_brute += Seconds(start);
      bool equal = reference.size() == matches.size();
      for (size_t k = 0; equal && k < matches.size(); ++k) {
        equal = reference[k].point2D_idx1 == matches[k].point2D_idx1 &&
                reference[k].point2D_idx2 == matches[k].point2D_idx2;
      }
      num_brute_equal += equal;
    }

    start = Clock::now();
    colmap::TwoViewGeometry geometry;
    const colmap::Camera camera1 = database.ReadCamera(image1.CameraId());
    const colmap::Camera camera2 = database.ReadCamera(image2.CameraId());
    geometry.Estimate(camera1, colmap::FeatureKeypointsToPointsVector(keypoints1),
                      camera2, colmap::FeatureKeypointsToPointsVector(keypoints2),
                      matches, colmap_ext::TwoViewGeometryOptions(options));
    t_verify += Seconds(start);
    ++num_pairs;
  }
  if (num_pairs == 0) {
    std::fprintf(stderr, "error: no pairs of %s found in %s\n", argv[2], argv[1]);
    return EXIT_FAILURE;
  }
  const double n = static_cast<double>(num_pairs);
  std::printf("pairs %zu, features per image %.0f (one thread)\n", num_pairs,
              num_features / (2 * n));
  std::printf("per pair: read %.4f s, COLMAP FLANN match %.4f s, exact match "
              "%.4f s (%s kernel; + prepare %.4f s), verify %.4f s",
              t_read / n, t_flann / n, t_exact / n, kernel_name.c_str(), t_cast / n,
              t_verify / n);
  if (brute_force) std::printf(", COLMAP brute force %.4f s", t_brute / n);
  std::printf("\nFLANN/exact matching time: %.2fx\n", t_flann / (t_exact + t_cast));
  std::printf("matches per pair: FLANN %.1f, exact %.1f, exact also found by FLANN "
              "%.1f%%\n", num_flann / n, num_exact / n, 100.0 * num_common / num_exact);
  if (brute_force) {
    std::printf("pairs where exact == COLMAP brute force: %zu of %zu\n",
                num_brute_equal, num_pairs);
  }
  return EXIT_SUCCESS;
}
