#include "parallel_sfm/georeference.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include <Eigen/SVD>
#include <ceres/rotation.h>

#include "base/similarity_transform.h"
#include "estimators/similarity_transform.h"
#include "optim/loransac.h"
#include "util/misc.h"

namespace colmap_ext {
namespace parallel_sfm {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

namespace {

// A prior's residual block is robust beyond this many standard deviations.
constexpr double kPriorLossSigmas = 3;
// The robust similarity's inlier threshold: this many standard deviations
// (3D) or this share of the priors' extent, whichever is larger.
constexpr double kAlignSigmas = 3;
constexpr double kAlignExtentShare = 0.01;
// A prior still this many standard deviations (combined over the axes) from
// its refined camera centre is named rejected.
constexpr double kFarSigmas = 5;
// The smooth part of the offsets: each image's averaged with this many
// images before and after it in name (capture) order.
constexpr int kSmoothHalfWindow = 4;
// Priors that disagree smoothly by more than this share of the block's
// extent (and their standard deviation) would bend it (PriorsBendModel).
constexpr double kBendExtentShare = 1e-3;
// An axis that sets the frame only is held in the BAs at this many times its
// standard deviation.
constexpr double kFrameOnlyScale = 1000;
// Priors whose second principal extent is below this share of the first lie
// on a line (one corridor strip): the roll about it is not theirs to fix.
constexpr double kCollinearShare = 0.05;

// The camera centre's offset from its prior per axis, in standard
// deviations: centre = -R(q)^T t.
struct CentrePriorCost {
  CentrePriorCost(const Eigen::Vector3d& prior, const Eigen::Vector3d& std_dev)
      : prior_(prior), std_dev_(std_dev) {}

  static ceres::CostFunction* Create(const Eigen::Vector3d& prior,
                                     const Eigen::Vector3d& std_dev) {
    return new ceres::AutoDiffCostFunction<CentrePriorCost, 3, 4, 3>(
        new CentrePriorCost(prior, std_dev));
  }

  template <typename T>
  bool operator()(const T* const qvec, const T* const tvec, T* residuals) const {
    const T inverse[4] = {qvec[0], -qvec[1], -qvec[2], -qvec[3]};
    T rotated[3];
    ceres::QuaternionRotatePoint(inverse, tvec, rotated);
    for (int i = 0; i < 3; ++i) {
      residuals[i] = (-rotated[i] - T(prior_(i))) / T(std_dev_(i));
    }
    return true;
  }

 private:
  const Eigen::Vector3d prior_;
  const Eigen::Vector3d std_dev_;
};

// The registered images of `model` with a prior: names, centres, priors.
struct PriorPairs {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> centres, priors;
};

PriorPairs PairsOf(const PositionPriors& priors,
                   const colmap::Reconstruction& model) {
  PriorPairs pairs;
  for (const colmap::image_t image_id : model.RegImageIds()) {
    const colmap::Image& image = model.Image(image_id);
    const auto prior = priors.positions.find(image.Name());
    if (prior == priors.positions.end()) continue;
    pairs.names.push_back(image.Name());
    pairs.centres.push_back(image.ProjectionCenter());
    pairs.priors.push_back(prior->second);
  }
  return pairs;
}

// The singular values of the centred points, largest first.
Eigen::Vector3d PrincipalExtents(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::MatrixXd centred(points.size(), 3);
  for (size_t i = 0; i < points.size(); ++i) {
    centred.row(static_cast<Eigen::Index>(i)) = (points[i] - mean).transpose();
  }
  return Eigen::JacobiSVD<Eigen::MatrixXd>(centred).singularValues();
}

double Extent(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

// RMS over the accepted residuals (in name order) of their offsets averaged
// over a window of neighbours: east-north and height.
Eigen::Vector2d SmoothOffsetRms(std::vector<PriorResidual> residuals) {
  residuals.erase(std::remove_if(residuals.begin(), residuals.end(),
                                 [](const PriorResidual& r) { return r.rejected; }),
                  residuals.end());
  std::sort(residuals.begin(), residuals.end(),
            [](const PriorResidual& a, const PriorResidual& b) {
              return a.image_name < b.image_name;
            });
  const int n = static_cast<int>(residuals.size());
  if (n == 0) return Eigen::Vector2d::Zero();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - kSmoothHalfWindow);
    const int hi = std::min(n - 1, i + kSmoothHalfWindow);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int j = lo; j <= hi; ++j) mean += residuals[j].offset;
    mean /= static_cast<double>(hi - lo + 1);
    sum += Eigen::Vector2d(mean.head<2>().squaredNorm(), mean.z() * mean.z());
  }
  return (sum / n).cwiseSqrt();
}

}  // namespace

bool PriorsBendModel(const double smooth, const double std_dev,
                     const double extent) {
  return smooth > std::max(std_dev, kBendExtentShare * extent);
}

ModelPriors PriorsForRefinement(const PositionPriors& priors, const PriorFit& fit) {
  ModelPriors model_priors{AcceptedPriors(priors, fit), fit.collinear};
  model_priors.horizontal_in_bundle =
      !PriorsBendModel(fit.smooth_horizontal, priors.std_dev.x(), fit.extent);
  model_priors.height_in_bundle =
      !PriorsBendModel(fit.smooth_height, priors.std_dev.z(), fit.extent);
  // Such an axis still holds the gauge it fixes (a flat block's height and
  // tilt), with a pull a million times weaker than its priors would have.
  Eigen::Vector3d& std_dev = model_priors.priors.std_dev;
  if (!model_priors.horizontal_in_bundle) std_dev.head<2>() *= kFrameOnlyScale;
  if (!model_priors.height_in_bundle) std_dev.z() *= kFrameOnlyScale;
  return model_priors;
}

bool GeoreferenceOptions::Check() const {
  CHECK_OPTION_GT(prior_position_std, 0.0);
  CHECK_OPTION_GT(prior_height_std, 0.0);
  return true;
}

PositionPriors PositionPriors::WithOptions(
    std::unordered_map<std::string, Eigen::Vector3d> positions,
    const GeoreferenceOptions& options) {
  PositionPriors priors;
  priors.positions = std::move(positions);
  priors.std_dev = Eigen::Vector3d(options.prior_position_std,
                                   options.prior_position_std,
                                   options.prior_height_std);
  return priors;
}

PriorFit AlignToPriors(const PositionPriors& priors,
                       colmap::Reconstruction* model) {
  const PriorPairs pairs = PairsOf(priors, *model);
  PriorFit fit = MeasurePriorFit(priors, *model, {});
  if (pairs.names.size() < 3) return fit;
  colmap::RANSACOptions ransac;
  ransac.max_error = std::max(kAlignSigmas * priors.std_dev.norm(),
                              kAlignExtentShare * Extent(pairs.priors));
  colmap::LORANSAC<colmap::SimilarityTransformEstimator<3>,
                   colmap::SimilarityTransformEstimator<3>>
      estimator(ransac);
  const auto report = estimator.Estimate(pairs.centres, pairs.priors);
  if (!report.success || report.support.num_inliers < 3) return fit;
  std::vector<Eigen::Vector3d> inliers, inlier_centres;
  std::vector<std::string> rejected;
  for (size_t i = 0; i < pairs.names.size(); ++i) {
    if (report.inlier_mask[i]) {
      inliers.push_back(pairs.priors[i]);
      inlier_centres.push_back(pairs.centres[i]);
    } else {
      rejected.push_back(pairs.names[i]);
    }
  }
  // A similarity needs the inliers to span a plane, not a line.
  const Eigen::Vector3d extents = PrincipalExtents(inliers);
  // The similarity of all inliers (not RANSAC's best sample's): the same
  // inliers give the same model, whatever the random draws.
  const std::vector<Eigen::Matrix3x4d> models =
      colmap::SimilarityTransformEstimator<3>().Estimate(inlier_centres, inliers);
  if (models.empty()) return fit;
  const colmap::SimilarityTransform3 transform(models[0]);
  model->Transform(transform);
  fit = MeasurePriorFit(priors, *model, rejected);
  fit.georeferenced = true;
  fit.collinear = extents(1) < kCollinearShare * extents(0);
  fit.scale = transform.Scale();
  return fit;
}

PriorFit MeasurePriorFit(const PositionPriors& priors,
                         const colmap::Reconstruction& model,
                         const std::vector<std::string>& rejected) {
  const std::unordered_set<std::string> rejected_names(rejected.begin(),
                                                       rejected.end());
  const PriorPairs pairs = PairsOf(priors, model);
  PriorFit fit;
  fit.num_registered = model.NumRegImages();
  fit.num_priors = pairs.names.size();
  double sum_horizontal = 0, sum_height = 0;
  size_t num_accepted = 0;
  for (size_t i = 0; i < pairs.names.size(); ++i) {
    PriorResidual residual;
    residual.image_name = pairs.names[i];
    residual.offset = pairs.centres[i] - pairs.priors[i];
    residual.rejected = rejected_names.count(pairs.names[i]) > 0;
    if (residual.rejected) {
      ++fit.num_rejected;
    } else {
      sum_horizontal += residual.offset.head<2>().squaredNorm();
      sum_height += residual.offset.z() * residual.offset.z();
      ++num_accepted;
    }
    fit.residuals.push_back(residual);
  }
  if (num_accepted > 0) {
    fit.rms_horizontal = std::sqrt(sum_horizontal / num_accepted);
    fit.rms_height = std::sqrt(sum_height / num_accepted);
  }
  const Eigen::Vector2d smooth = SmoothOffsetRms(fit.residuals);
  fit.smooth_horizontal = smooth(0);
  fit.smooth_height = smooth(1);
  std::vector<Eigen::Vector3d> accepted;
  for (size_t i = 0; i < pairs.names.size(); ++i) {
    if (!fit.residuals[i].rejected) accepted.push_back(pairs.priors[i]);
  }
  fit.extent = accepted.empty() ? 0 : Extent(accepted);
  return fit;
}

PriorFit FinalPriorFit(const PositionPriors& priors,
                       const colmap::Reconstruction& model,
                       std::vector<std::string> rejected) {
  const PriorFit fit = MeasurePriorFit(priors, model, rejected);
  for (const PriorResidual& r : fit.residuals) {
    if (!r.rejected &&
        r.offset.cwiseQuotient(priors.std_dev).norm() > kFarSigmas) {
      rejected.push_back(r.image_name);
    }
  }
  return MeasurePriorFit(priors, model, rejected);
}

PositionPriors AcceptedPriors(const PositionPriors& priors, const PriorFit& fit) {
  PositionPriors accepted;
  accepted.std_dev = priors.std_dev;
  for (const PriorResidual& residual : fit.residuals) {
    if (!residual.rejected) {
      accepted.positions.emplace(residual.image_name,
                                 priors.positions.at(residual.image_name));
    }
  }
  return accepted;
}

size_t AddPriorResiduals(const PositionPriors& priors,
                         colmap::Reconstruction* reconstruction,
                         ceres::Problem* problem) {
  size_t num_added = 0;
  for (const colmap::image_t image_id : reconstruction->RegImageIds()) {
    colmap::Image& image = reconstruction->Image(image_id);
    const auto prior = priors.positions.find(image.Name());
    if (prior == priors.positions.end()) continue;
    double* qvec = image.Qvec().data();
    double* tvec = image.Tvec().data();
    // An image without observations in this problem has no pose in it.
    if (!problem->HasParameterBlock(qvec) || !problem->HasParameterBlock(tvec)) {
      continue;
    }
    problem->AddResidualBlock(CentrePriorCost::Create(prior->second, priors.std_dev),
                              new ceres::CauchyLoss(kPriorLossSigmas), qvec,
                              tvec);
    ++num_added;
  }
  return num_added;
}

void AddPriorsToBundle(const PositionPriors* priors,
                       colmap::BundleAdjustmentOptions* ba_options) {
  if (priors == nullptr || priors->Empty()) return;
  ba_options->add_residuals = [priors](colmap::Reconstruction* reconstruction,
                                       ceres::Problem* problem) {
    AddPriorResiduals(*priors, reconstruction, problem);
  };
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
