// The final global bundle adjustment of the merged model (paper Sec. III.E
// step 4), which COLMAP's hierarchical_mapper lacks. In order:
//  1. Tie points are selected (tie_points.h: track length, reprojection
//     error, image coverage, a cap per image; no error limit, as the
//     clusters' intrinsics of a shared camera still disagree) and all
//     cameras and intrinsics are bundle-adjusted on them (COLMAP's
//     BundleAdjuster), the points where their clusters put them. (The merge
//     filters nothing: each cluster calibrated its own intrinsics and
//     overlap poses, so until the cameras are adjusted together a filter
//     would drop good points. Re-estimating every point before this BA
//     changed nothing but its time: docs/benchmarks.md.)
//  2. Every point is re-estimated with the adjusted cameras and filtered as
//     COLMAP's mapper does; COLMAP's track completion, merging and
//     re-triangulation create the tracks across the cluster borders; points
//     are re-estimated and filtered again, and bad images filtered, so every
//     point of the written model fits the final cameras. (A second
//     tie-point BA here, with the tracks across the borders, brought the
//     cameras a few per cent nearer the truth for a fifth to a third of
//     the refinement's time: docs/benchmarks.md.)
//  3. Optionally (GlobalRefinementOptions::all_points), COLMAP's mapper's
//     own global refinement: BA of all cameras and points, track
//     completion, filter, until few observations change.
// All BAs are COLMAP's global BA under a Cauchy loss, with the direct sparse
// solver up to a larger number of images (RefinementBundleOptions). A small
// model (GlobalRefinementOptions::colmap_refinement_max_images) takes step
// 3 with COLMAP's squared loss, run to convergence: its mapper's objective.
#pragma once

#include <functional>
#include <string>
#include <unordered_set>
#include <vector>

#include "base/database_cache.h"
#include "base/reconstruction.h"
#include "common/stop.h"
#include "controllers/incremental_mapper.h"
#include "optim/bundle_adjustment.h"
#include "parallel_sfm/georeference.h"
#include "parallel_sfm/tie_points.h"

namespace colmap_ext {
namespace parallel_sfm {

struct GlobalRefinementOptions {
  // Skip the whole step (to measure what it buys).
  bool enabled = true;
  // After the tie-point BA, COLMAP's global refinement of all cameras and
  // points (its mapper's last step; the paper uses tie points only): a
  // little nearer the truth and a lower error at 1,000 images, for more
  // refinement time (docs/benchmarks.md).
  bool all_points = false;
  // The refinement's bundle adjustments (tie points, all points) put their
  // residuals under a Cauchy loss of this scale (px, >= 0; 0: squared, as
  // COLMAP's global BA). 1 px, because the few 1-4 px observations that
  // pass COLMAP's 4 px filter (wrong matches) bend a flat block into a
  // bowl: camera centres 0.056 -> 0.025 m at 1,000 images.
  double cauchy_scale = 1;
  // They stop when an iteration lowers the cost by less than this share
  // (>= 0; COLMAP's global BA: 0, which under the Cauchy loss runs to
  // Mapper.ba_global_max_num_iterations). 1e-4: at 1,000 images each
  // iteration costs ~4 s (the cameras' linear solve), and 1e-6 took two
  // tie-point BAs 58 iterations (242 s, 0.99x hierarchical_mapper's time)
  // for camera centres 0.0229 against 0.0246 m with 1e-4 (23 iterations;
  // mapper 0.0291); 1e-3 leaves a bend (0.078 against 0.023 m).
  double function_tolerance = 1e-4;
  // Up to this many images (>= 0) they solve with the sparse direct Schur
  // solver, above it with preconditioned conjugate gradients (COLMAP 3.8's
  // global BA switches above 1,000 images; patches/0005). At 3,000 images
  // the direct solver refined in 386 s against 536 s, to camera centres
  // 0.179 against 0.288 m (x / y 0.015 against 0.077 m: the conjugate
  // gradients' inexact steps stop short), peak 5,017 against 4,776 MiB
  // (docs/benchmarks.md). Not measured above 3,000 images.
  int max_images_direct_solver = 10000;
  // Models of up to this many registered images (>= 0; 0: none) are
  // refined as COLMAP's mapper ends instead: all_points, a squared loss and
  // no function tolerance in every BA of the refinement, whatever the three
  // options above say. On the real sets that puts the cameras within
  // mapper's spread over its initial pair (the tie-point schedule lies
  // outside it). On generated
  // flat blocks it follows mapper's distance to the truth (90 images 0.94x
  // on the mean, 300 images 1.04x; the tie-point schedule 0.49x and 0.75x)
  // and bends the block as it grows (1,000 images 0.086 against 0.037 m;
  // docs/benchmarks.md).
  int colmap_refinement_max_images = 100;
  TiePointOptions tie_points;

  // These options as they apply to a model of `num_reg_images` images.
  [[nodiscard]] GlobalRefinementOptions ForModel(size_t num_reg_images) const;
  // Whether a model of `num_reg_images` takes COLMAP's refinement.
  [[nodiscard]] bool TakesColmapRefinement(size_t num_reg_images) const;
  [[nodiscard]] bool Check() const;
};

// How the bundle adjustment of the cameras on the tie points ended.
enum class TieAdjustment {
  kConverged,     // Ceres reached its tolerances
  kNotConverged,  // stopped at Mapper.ba_global_max_num_iterations
  kFailed,        // Ceres failed; the cameras are those before it
  kSkipped,       // fewer than 2 registered images, or no tie point
};
const char* TieAdjustmentText(TieAdjustment outcome);

struct TieAdjustmentResult {
  TieAdjustment outcome = TieAdjustment::kSkipped;
  int iterations = 0;
};

// The model after one step of the refinement.
struct RefinementStep {
  std::string name;
  size_t num_points = 0, num_observations = 0;
  double mean_track_length = 0, reproj_error = 0;
  double seconds = 0;  // since the refinement began
};

struct RefinementSummary {
  // The model took COLMAP's refinement
  // (GlobalRefinementOptions::colmap_refinement_max_images).
  bool colmap_refinement = false;
  size_t num_points_before = 0;
  size_t num_tie_points = 0;  // of the last tie-point BA
  size_t num_points_after = 0;
  double reproj_error_before = 0;
  double reproj_error_after = 0;
  // The tie-point BA (step 1): how it ended, its iterations, and whether
  // it ran (1) or the model went to COLMAP's refinement alone (0).
  TieAdjustmentResult tie_adjustment;
  int tie_rounds = 0;
  // GlobalRefinementOptions::all_points only (else kSkipped and 0): how
  // the last BA on all points ended, with the Ceres iterations of all its
  // rounds (BA, track completion, filter), and the rounds.
  TieAdjustmentResult all_points_adjustment;
  int all_points_rounds = 0;
  // Re-estimations of all points with the cameras fixed, and those of them
  // that did not converge.
  int point_passes = 0, point_passes_not_converged = 0;
  // How far the refinement moved the camera centres (model units; the BA
  // keeps COLMAP's gauge, so no alignment): RMS and largest, over the images
  // registered before and after.
  double camera_shift_rms = 0, camera_shift_max = 0;
  // Points deleted by the filters (COLMAP's mapper thresholds): too large a
  // reprojection error in all but one image, too small a triangulation
  // angle.
  size_t points_dropped_reprojection = 0, points_dropped_angle = 0;
  // The model after each step, in order (the first: as merged).
  std::vector<RefinementStep> steps;
  double seconds = 0;
};

// Watching and stopping a refinement that may take an hour (each member
// optional; all are called on the calling thread).
struct RefinementMonitor {
  // Polled after every Ceres iteration of its bundle adjustments and between
  // its steps; when it returns true the refinement throws Stopped, leaving
  // the model part-refined (for the caller to discard).
  StopCallback stop;
  // Each step as soon as it is done (those of RefinementSummary::steps).
  std::function<void(const RefinementStep& step)> on_step;
  // After each iteration of a bundle adjustment: what it adjusts ("points",
  // "cameras on N tie points", "cameras and all points"), the
  // iterations done, its iteration limit, the seconds since it began.
  std::function<void(const std::string& adjustment, int iterations,
                     int max_iterations, double seconds)>
      on_iteration;
};

// What a BA of the refinement holds fixed so that its solution is unique:
// COLMAP's global BA's gauge (the first pose and one coordinate of the
// second camera's position); nothing when position priors fix it; the
// first pose when the priors lie on a line (the roll about it is free).
enum class BundleGauge { kColmap, kPriors, kPriorsOnALine };
BundleGauge GaugeOf(const ModelPriors* priors);

// All of `reg_image_ids` (at least 2) in a BA with `gauge`.
colmap::BundleAdjustmentConfig GlobalBundleAdjustmentConfig(
    const std::vector<colmap::image_t>& reg_image_ids,
    BundleGauge gauge = BundleGauge::kColmap);

// COLMAP's global BA options (Mapper.ba_global_*) with the refinement's
// Cauchy loss, function tolerance and direct-solver limit, and the residuals
// of `priors` when given (they must outlive the options).
colmap::BundleAdjustmentOptions RefinementBundleOptions(
    const GlobalRefinementOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const ModelPriors* priors = nullptr);

// BA of all registered images and cameras of `reconstruction` on
// `tie_points` only (in a copy; the refined cameras are copied back unless
// Ceres failed), with `gauge`. Throws Stopped as RefineGlobally.
TieAdjustmentResult AdjustOnTiePoints(
    const colmap::BundleAdjustmentOptions& ba_options,
    const std::unordered_set<colmap::point3D_t>& tie_points,
    colmap::Reconstruction* reconstruction,
    const RefinementMonitor& monitor = {},
    BundleGauge gauge = BundleGauge::kColmap);

// Where a model to refine comes from: merged from clusters, or one cluster's
// model as COLMAP's mapper made it (no merge: no cluster borders, no other
// cluster's intrinsics).
enum class ModelSource { kMerged, kOneCluster };

// `mapper_options` supplies the bundle-adjustment, triangulation and filter
// settings, as for COLMAP's mapper; `database_cache` must hold every image
// of `reconstruction` with its correspondences. With `priors` (the model
// already aligned to them, AlignToPriors) every BA holds the camera centres
// to them and leaves the gauge to them. A kOneCluster model that takes
// COLMAP's refinement (all_points) skips steps 1-3: it ends as COLMAP's
// mapper ends.
[[nodiscard]] RefinementSummary RefineGlobally(
    const GlobalRefinementOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    const colmap::DatabaseCache& database_cache,
    colmap::Reconstruction* reconstruction,
    const RefinementMonitor& monitor = {},
    const ModelPriors* priors = nullptr,
    ModelSource source = ModelSource::kMerged);

}  // namespace parallel_sfm
}  // namespace colmap_ext
