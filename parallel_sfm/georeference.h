// Georeferencing with the images' position priors (GPS / RTK camera centres
// in a local metric frame, x east, y north, z up): not in the paper. Each
// cluster model is put into the priors' frame by a robust similarity before
// the merge, the merged model once more before the final refinement, and
// every bundle adjustment of the refinement holds each camera centre to its
// prior (a residual per axis in standard deviations, under a Cauchy loss),
// with the gauge left to the priors. Priors that the robust similarity
// rejects take no part; what is left of each prior after the refinement is
// measured and the far ones named.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "base/reconstruction.h"
#include "optim/bundle_adjustment.h"

namespace colmap_ext {
namespace parallel_sfm {

struct GeoreferenceOptions {
  // Standard deviation of a prior's east and north (m, > 0): consumer GPS.
  // RTK: 0.05.
  double prior_position_std = 5;
  // Standard deviation of a prior's height (m, > 0): a GPS height is its
  // worst axis. RTK: 0.1.
  double prior_height_std = 10;

  [[nodiscard]] bool Check() const;
};

// The camera centres' priors of a survey, by image name, in one local
// metric frame (metres, z up), with their standard deviations per axis.
struct PositionPriors {
  std::unordered_map<std::string, Eigen::Vector3d> positions;
  Eigen::Vector3d std_dev = Eigen::Vector3d(5, 5, 10);

  bool Empty() const { return positions.empty(); }
  // The priors with these standard deviations.
  static PositionPriors WithOptions(
      std::unordered_map<std::string, Eigen::Vector3d> positions,
      const GeoreferenceOptions& options);
};

// How far a camera centre lies from its prior, in metres, after the robust
// similarity or the refinement.
struct PriorResidual {
  std::string image_name;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // centre - prior (m)
  // Of the priors the robust similarity rejected: it took no part in the
  // bundle adjustments.
  bool rejected = false;
};

// One model's fit to its priors.
struct PriorFit {
  // The model is in the priors' frame (at least 3 of its registered images
  // have priors that a similarity fits).
  bool georeferenced = false;
  // The accepted priors lie on a line (one corridor strip), which leaves the
  // roll about it free: the refinement holds the first image's pose.
  bool collinear = false;
  size_t num_registered = 0;  // registered images
  size_t num_priors = 0;      // of them, with a prior
  size_t num_rejected = 0;    // of those, rejected by the robust similarity
  // RMS of the accepted priors' offsets (m): east-north and height.
  double rms_horizontal = 0, rms_height = 0;
  // The robust similarity's scale (model units to metres).
  double scale = 1;
  // The smooth part of the accepted offsets (m): each image's offset
  // averaged with its neighbours in capture (name) order, RMS over the
  // images; east-north and height. White GPS noise leaves about a third of
  // its standard deviation; a receiver whose heights drift leaves the drift.
  double smooth_horizontal = 0, smooth_height = 0;
  // The extent of the accepted priors (m, the diagonal of their box).
  double extent = 0;
  // After the refinement: whether each axis held the centres in its BAs
  // (ModelPriors) or set the frame only.
  bool horizontal_in_bundle = true, height_in_bundle = true;
  std::vector<PriorResidual> residuals;  // one per image with a prior
};

// Aligns `model` to the priors of its registered images: LO-RANSAC of a
// similarity on the camera centres (COLMAP's estimator), inliers within
// 3 standard deviations (3D) or 1 % of the priors' extent, whichever is
// larger (a model not yet adjusted to the priors may bend by more than an
// RTK prior's noise; a 100 m outlier lies beyond both). Transforms the
// model when at least 3 inliers; returns the fit (georeferenced false and
// the model untouched otherwise).
PriorFit AlignToPriors(const PositionPriors& priors, colmap::Reconstruction* model);

// The offsets of `model`'s camera centres from their priors, the rejected
// ones (`rejected`, by name) marked and left out of the RMS.
PriorFit MeasurePriorFit(const PositionPriors& priors,
                         const colmap::Reconstruction& model,
                         const std::vector<std::string>& rejected);

// MeasurePriorFit after the refinement: `rejected` and the priors still
// farther than 5 standard deviations (per axis, combined) from their
// camera centre are marked rejected (their Cauchy loss kept their pull
// small).
PriorFit FinalPriorFit(const PositionPriors& priors,
                       const colmap::Reconstruction& model,
                       std::vector<std::string> rejected);

// The priors of `fit`'s accepted images only.
PositionPriors AcceptedPriors(const PositionPriors& priors, const PriorFit& fit);

// A georeferenced model's priors for its refinement: the accepted ones, and
// whether they lie on a line (PriorFit::collinear). An axis whose priors
// disagree smoothly with the model by more than they can bend it
// (PriorsBendModel) sets the frame only: the similarity used it, and the BAs
// hold it at 1,000 times its standard deviation (the gauge, no bend).
struct ModelPriors {
  PositionPriors priors;
  bool collinear = false;
  bool horizontal_in_bundle = true, height_in_bundle = true;
};

// Whether the smooth part of the priors' offsets on an axis (`smooth`, m)
// exceeds both their standard deviation `std_dev` and 0.1 % of the block's
// `extent`: then holding the centres to them would bend the model (a GPS
// height drifting by tens of metres), while a model's own bend (a bowl of
// 0.2 m over a 2 km block) stays below the extent's share.
bool PriorsBendModel(double smooth, double std_dev, double extent);

// The priors for the refinement of a model that AlignToPriors aligned with
// `fit`: the accepted ones, each axis in the BAs unless PriorsBendModel.
ModelPriors PriorsForRefinement(const PositionPriors& priors, const PriorFit& fit);

// For colmap::BundleAdjustmentOptions::add_residuals: a residual block per
// registered image with a prior whose pose is in the problem, the centre's
// offset from the prior per axis in standard deviations, under a Cauchy
// loss of 3 standard deviations. Returns how many were added.
size_t AddPriorResiduals(const PositionPriors& priors,
                         colmap::Reconstruction* reconstruction,
                         ceres::Problem* problem);

// `ba_options` with the priors' residuals added to each of its problems.
// `priors` must outlive the options.
void AddPriorsToBundle(const PositionPriors* priors,
                       colmap::BundleAdjustmentOptions* ba_options);

}  // namespace parallel_sfm
}  // namespace colmap_ext
