#include "parallel_sfm/model_merger.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "base/similarity_transform.h"
#include "estimators/similarity_transform.h"
#include "optim/loransac.h"
#include "util/logging.h"
#include "util/misc.h"

namespace colmap_ext {
namespace parallel_sfm {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool MergeOptions::Check() const {
  CHECK_OPTION_GE(min_common_points, 3);
  CHECK_OPTION_GT(min_inlier_ratio, 0.0);
  CHECK_OPTION_LE(min_inlier_ratio, 1.0);
  CHECK_OPTION_GT(max_relative_error, 0.0);
  return true;
}

std::vector<std::pair<colmap::point3D_t, colmap::point3D_t>> FindCommonPoints(
    const colmap::Reconstruction& a, const colmap::Reconstruction& b) {
  std::set<std::pair<colmap::point3D_t, colmap::point3D_t>> common;
  for (const colmap::image_t image_id : a.FindCommonRegImageIds(b)) {
    const colmap::Image& image_a = a.Image(image_id);
    const colmap::Image& image_b = b.Image(image_id);
    const colmap::point2D_t n =
        std::min(image_a.NumPoints2D(), image_b.NumPoints2D());
    for (colmap::point2D_t idx = 0; idx < n; ++idx) {
      const auto& pa = image_a.Point2D(idx);
      const auto& pb = image_b.Point2D(idx);
      if (pa.HasPoint3D() && pb.HasPoint3D()) {
        common.emplace(pa.Point3DId(), pb.Point3DId());
      }
    }
  }
  return {common.begin(), common.end()};
}

MergedPointCounts CountMergedPoints(const colmap::Reconstruction& a,
                                    const colmap::Reconstruction& b) {
  MergedPointCounts counts;
  for (const auto& [id, point] : b.Points3D()) {
    size_t num_new = 0, num_old = 0;
    std::set<colmap::point3D_t> old_ids;
    for (const colmap::TrackElement& el : point.Track().Elements()) {
      if (!a.ExistsImage(el.image_id)) {
        ++num_new;
        continue;
      }
      const colmap::Point2D& p = a.Image(el.image_id).Point2D(el.point2D_idx);
      if (p.HasPoint3D()) {
        ++num_old;
        old_ids.insert(p.Point3DId());
      } else {
        ++num_new;
      }
    }
    if (old_ids.size() == 1 && num_new + num_old >= 2) {
      ++counts.fused;
    } else if (num_new >= 2) {
      ++counts.kept;
    } else {
      ++counts.conflicting;
    }
  }
  return counts;
}

namespace {

// Median distance of the points to their component-wise median.
double PointCloudRadius(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return 0;
  Eigen::Vector3d median;
  for (int d = 0; d < 3; ++d) {
    std::vector<double> v;
    for (const auto& p : points) v.push_back(p(d));
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    median(d) = v[v.size() / 2];
  }
  std::vector<double> dist;
  for (const auto& p : points) dist.push_back((p - median).norm());
  std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
  return dist[dist.size() / 2];
}

}  // namespace

Sim3Estimate EstimateSim3(const colmap::Reconstruction& a,
                          const colmap::Reconstruction& b,
                          const MergeOptions& options) {
  Sim3Estimate estimate;
  const auto common = FindCommonPoints(a, b);
  estimate.num_common = common.size();
  if (common.size() < static_cast<size_t>(options.min_common_points)) {
    return estimate;
  }
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& [pa, pb] : common) {
    src.push_back(b.Point3D(pb).XYZ());
    dst.push_back(a.Point3D(pa).XYZ());
  }
  const double radius = PointCloudRadius(dst);
  if (radius <= 0) return estimate;
  colmap::RANSACOptions ransac_options;
  ransac_options.max_error = options.max_relative_error * radius;
  ransac_options.min_inlier_ratio = options.min_inlier_ratio;
  ransac_options.max_num_trials = 10000;
  colmap::LORANSAC<colmap::SimilarityTransformEstimator<3>,
                   colmap::SimilarityTransformEstimator<3>>
      ransac(ransac_options);
  const auto report = ransac.Estimate(src, dst);
  if (!report.success) return estimate;
  estimate.num_inliers = report.support.num_inliers;
  double sum_sq = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    if (!report.inlier_mask[i]) continue;
    sum_sq += (report.model * src[i].homogeneous() - dst[i]).squaredNorm();
  }
  estimate.relative_rms =
      std::sqrt(sum_sq / std::max<size_t>(1, estimate.num_inliers)) / radius;
  estimate.b_to_a = report.model;
  estimate.success =
      estimate.num_inliers >= static_cast<size_t>(options.min_common_points) &&
      estimate.num_inliers >= options.min_inlier_ratio * common.size();
  return estimate;
}

double CameraDisplacement(const colmap::Reconstruction& b,
                          const Eigen::Matrix3x4d& b_to_a) {
  double sum_sq = 0;
  size_t n = 0;
  for (const colmap::image_t image_id : b.RegImageIds()) {
    const Eigen::Vector3d c = b.Image(image_id).ProjectionCenter();
    sum_sq += (b_to_a * c.homogeneous() - c).squaredNorm();
    ++n;
  }
  return n == 0 ? 0 : std::sqrt(sum_sq / n);
}

double CommonCameraDistance(const colmap::Reconstruction& a,
                            const colmap::Reconstruction& b) {
  const std::vector<colmap::image_t> common = a.FindCommonRegImageIds(b);
  if (common.empty()) return -1;
  double sum_sq = 0;
  for (const colmap::image_t image_id : common) {
    sum_sq += (a.Image(image_id).ProjectionCenter() -
               b.Image(image_id).ProjectionCenter())
                  .squaredNorm();
  }
  return std::sqrt(sum_sq / common.size());
}

namespace {

// Which models are still separate (not merged into another), the common
// points of each pair of them, and the pairs that failed to merge.
class MergeCandidates {
 public:
  explicit MergeCandidates(const std::vector<colmap::Reconstruction>& models)
      : alive_(models.size(), 1),
        common_(models.size(), std::vector<size_t>(models.size(), 0)) {
    for (size_t k = 0; k < models.size(); ++k) CountPairsOf(models, k);
  }

  bool Alive(const size_t i) const { return alive_[i] != 0; }

  // The pair with the most common points that has not failed, the model
  // with more registered images first; false when none is left.
  bool Best(const std::vector<colmap::Reconstruction>& models, int* a,
            int* b) const {
    size_t best_common = 0;
    *a = *b = -1;
    for (size_t i = 0; i < alive_.size(); ++i) {
      for (size_t j = i + 1; j < alive_.size(); ++j) {
        if (!alive_[i] || !alive_[j] || failed_.count({int(i), int(j)})) continue;
        if (common_[i][j] > best_common) {
          best_common = common_[i][j];
          *a = static_cast<int>(i);
          *b = static_cast<int>(j);
        }
      }
    }
    if (*a < 0) return false;
    if (models[*a].NumRegImages() < models[*b].NumRegImages()) std::swap(*a, *b);
    return true;
  }

  void Failed(const int a, const int b) {
    failed_.emplace(std::min(a, b), std::max(a, b));
  }

  // `from` now lives in `into`: only the pairs of `into` need counting
  // again, and it may merge with models it failed with before.
  void Merged(const std::vector<colmap::Reconstruction>& models, const int into,
              const int from) {
    alive_[from] = 0;
    CountPairsOf(models, into);
    for (auto it = failed_.begin(); it != failed_.end();) {
      it = (it->first == into || it->second == into) ? failed_.erase(it)
                                                     : std::next(it);
    }
  }

 private:
  void CountPairsOf(const std::vector<colmap::Reconstruction>& models,
                    const size_t k) {
    for (size_t other = 0; other < models.size(); ++other) {
      if (other == k || !alive_[other]) continue;
      const size_t i = std::min(k, other), j = std::max(k, other);
      common_[i][j] = FindCommonPoints(models[i], models[j]).size();
    }
  }

  std::vector<char> alive_;
  std::vector<std::vector<size_t>> common_;  // [i][j], i < j
  std::set<std::pair<int, int>> failed_;
};

// Merges b into a with COLMAP's track merging (patches/0003) by `b_to_a`,
// counting what became of b's points.
void MergeInto(const int a, const int b, const Eigen::Matrix3x4d& b_to_a,
               std::vector<colmap::Reconstruction>* models, MergeLogEntry* entry) {
  colmap::Reconstruction& into = (*models)[a];
  entry->points_a = into.NumPoints3D();
  entry->points_b = (*models)[b].NumPoints3D();
  entry->counts = CountMergedPoints(into, (*models)[b]);
  // No reprojection filter (see the top of model_merger.h).
  into.MergeWithTransform((*models)[b], colmap::SimilarityTransform3(b_to_a),
                          std::numeric_limits<double>::max());
  entry->points_after = into.NumPoints3D();
  entry->success = true;
}

// Estimates the Sim3 of model b into model a and, when it holds (and, for
// two models in the priors' frame, agrees with it), merges b into a; two
// models in the priors' frame whose Sim3 does not hold are merged as they
// stand when their common images agree.
MergeLogEntry TryMerge(const MergeOptions& options, const int a, const int b,
                       const PriorFrames* frames,
                       std::vector<colmap::Reconstruction>* models) {
  MergeLogEntry entry;
  entry.model_a = a;
  entry.model_b = b;
  const Sim3Estimate sim3 = EstimateSim3((*models)[a], (*models)[b], options);
  entry.num_common = sim3.num_common;
  entry.num_inliers = sim3.num_inliers;
  entry.relative_rms = sim3.relative_rms;
  const bool in_prior_frame =
      frames && frames->georeferenced[a] && frames->georeferenced[b];
  bool holds = sim3.success;
  if (!sim3.success) {
    entry.reason = sim3.num_common < size_t(options.min_common_points)
                       ? "too few common points"
                       : "too few Sim3 inliers";
  } else if (in_prior_frame) {
    entry.sim3_displacement = CameraDisplacement((*models)[b], sim3.b_to_a);
    if (entry.sim3_displacement > frames->tolerance) {
      holds = false;
      entry.reason = colmap::StringPrintf(
          "the Sim3 moves the cameras %.2f m in the priors' frame (> %.2f m)",
          entry.sim3_displacement, frames->tolerance);
    }
  }
  if (holds) {
    MergeInto(a, b, sim3.b_to_a, models, &entry);
    return entry;
  }
  if (!in_prior_frame) return entry;
  entry.common_distance = CommonCameraDistance((*models)[a], (*models)[b]);
  if (entry.common_distance < 0 || entry.common_distance > frames->tolerance) {
    entry.reason += entry.common_distance < 0
                        ? "; no common image to check the priors' frame"
                        : colmap::StringPrintf(
                              "; the common images are %.2f m apart in the "
                              "priors' frame (> %.2f m)",
                              entry.common_distance, frames->tolerance);
    return entry;
  }
  MergeInto(a, b, Eigen::Matrix3x4d::Identity(), models, &entry);
  entry.by_priors = true;
  entry.reason += colmap::StringPrintf(
      "; merged in the priors' frame (common images %.2f m apart)",
      entry.common_distance);
  return entry;
}

}  // namespace

ModelMerger::ModelMerger(const MergeOptions& options) : options_(options) {
  CHECK(options_.Check());
}

std::vector<colmap::Reconstruction> ModelMerger::Merge(
    std::vector<colmap::Reconstruction> models,
    const StopCallback& stop, const PriorFrames* frames) {
  CHECK(!frames || (frames->georeferenced.size() == models.size() &&
                    frames->tolerance > 0));
  MergeCandidates candidates(models);
  int a = -1, b = -1;
  while (!(stop && stop()) && candidates.Best(models, &a, &b)) {
    log_.push_back(TryMerge(options_, a, b, frames, &models));
    if (log_.back().success) {
      candidates.Merged(models, a, b);
    } else {
      candidates.Failed(a, b);
    }
  }
  std::vector<colmap::Reconstruction> result;
  for (size_t i = 0; i < models.size(); ++i) {
    if (candidates.Alive(i)) result.push_back(std::move(models[i]));
  }
  std::sort(result.begin(), result.end(),
            [](const colmap::Reconstruction& x, const colmap::Reconstruction& y) {
              return x.NumRegImages() > y.NumRegImages();
            });
  return result;
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
