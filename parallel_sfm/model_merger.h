// Merging of cluster models (paper Sec. III.E, step 3): candidate merges are
// ordered by the number of common 3D points (the same image keypoint
// triangulated in both models), a similarity transform is estimated by
// LO-RANSAC from those 3D-3D correspondences, and the tracks are merged by
// COLMAP's track merging with that transform (Reconstruction::
// MergeWithTransform, patches/0003). A merge that fails its checks is not
// forced: both models stay. Nothing is filtered here: each cluster has its
// own intrinsics and poses of the overlap images, so the merged points fit
// the merged cameras only once the global refinement has adjusted them
// together (global_refinement.h); a reprojection filter at this point
// dropped a third of the points of a dense survey (docs/design.md).
// With position priors (not in the paper) two models that are both in the
// priors' frame are checked by it: a Sim3 that moves the cameras farther
// than the priors allow is refused, and a pair whose Sim3 fails (or is
// refused) is merged as it stands, in the priors' frame, when its common
// images agree there.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "base/reconstruction.h"
#include "common/stop.h"

namespace colmap_ext {
namespace parallel_sfm {

struct MergeOptions {
  // A candidate merge needs at least this many common 3D points, >= 3.
  int min_common_points = 30;
  // ... and at least this share of them as Sim3 inliers, (0, 1].
  double min_inlier_ratio = 0.3;
  // RANSAC inlier threshold as a fraction of the target model's point-cloud
  // radius (median distance to the median point), > 0.
  double max_relative_error = 0.02;

  [[nodiscard]] bool Check() const;
};

// (point in a, point in b) for every image keypoint triangulated in both.
std::vector<std::pair<colmap::point3D_t, colmap::point3D_t>> FindCommonPoints(
    const colmap::Reconstruction& a, const colmap::Reconstruction& b);

struct Sim3Estimate {
  bool success = false;
  Eigen::Matrix3x4d b_to_a = Eigen::Matrix3x4d::Zero();
  size_t num_common = 0;
  size_t num_inliers = 0;
  // RMS of the inliers' 3D residuals, relative to the target's radius.
  double relative_rms = 0;
};

// Similarity transform taking model b's frame into model a's.
Sim3Estimate EstimateSim3(const colmap::Reconstruction& a,
                          const colmap::Reconstruction& b,
                          const MergeOptions& options);

// What COLMAP's track merging (Reconstruction::Merge) does with each point of
// the model merged in, b, counted on a and b before the merge:
//  - fused: it observes keypoints of exactly one point of a, which it joins
//    (the same keypoint triangulated in both clusters is one track);
//  - kept: it observes no keypoint of a point of a and is added as it is, or
//    observes keypoints of several points of a and keeps, as a point of its
//    own, its >= 2 observations that none of them has;
//  - conflicting: dropped, it observes keypoints of several points of a and
//    has fewer than 2 other observations (or has < 2 observations in all).
struct MergedPointCounts {
  size_t kept = 0, fused = 0, conflicting = 0;
};
MergedPointCounts CountMergedPoints(const colmap::Reconstruction& a,
                                    const colmap::Reconstruction& b);

// Which input models the position priors put into their frame (metres;
// georeference.h AlignToPriors), and how far apart (m) two such models'
// cameras may be for the priors to vouch for a merge: about what the
// priors' own errors allow.
struct PriorFrames {
  std::vector<bool> georeferenced;  // per input model
  double tolerance = 0;             // > 0
};

// The RMS distance (m) a similarity `b_to_a` moves model b's camera centres.
double CameraDisplacement(const colmap::Reconstruction& b,
                          const Eigen::Matrix3x4d& b_to_a);

// The RMS distance between the camera centres of the images registered in
// both models; -1 when none is.
double CommonCameraDistance(const colmap::Reconstruction& a,
                            const colmap::Reconstruction& b);

struct MergeLogEntry {
  int model_a = -1, model_b = -1;  // indices into the input models
  size_t num_common = 0, num_inliers = 0;
  double relative_rms = 0;
  bool success = false;
  // Merged in the priors' frame, as the models stood (no Sim3).
  bool by_priors = false;
  // With priors: how far the Sim3 moves b's cameras (m), how far apart
  // the common images' centres are (m); -1 when not measured.
  double sim3_displacement = -1, common_distance = -1;
  std::string reason;  // why it failed, or why the priors merged it
  // Points of the two models before and of the merged model after, and how
  // the points of b went (above).
  size_t points_a = 0, points_b = 0, points_after = 0;
  MergedPointCounts counts;
};

class ModelMerger {
 public:
  explicit ModelMerger(const MergeOptions& options);

  // Merges greedily, most common points first, until no candidate is left.
  // Returns the resulting models, largest first. With `frames` (one entry
  // per model), pairs of models in the priors' frame are checked and, when
  // their Sim3 does not hold, merged in it (top of this file).
  std::vector<colmap::Reconstruction> Merge(
      std::vector<colmap::Reconstruction> models,
      const StopCallback& stop = nullptr, const PriorFrames* frames = nullptr);

  const std::vector<MergeLogEntry>& Log() const { return log_; }

 private:
  MergeOptions options_;
  std::vector<MergeLogEntry> log_;
};

}  // namespace parallel_sfm
}  // namespace colmap_ext
