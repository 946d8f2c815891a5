#include "colmap_ext/database/view_graph_reader.h"

#include <unordered_map>

namespace colmap_ext {
namespace {

using Points = std::vector<Eigen::Vector2d>;

class KeypointCache {
 public:
  explicit KeypointCache(const colmap::Database& database) : database_(database) {}
  const colmap::FeatureKeypoints& Get(const colmap::image_t image_id) {
    auto it = keypoints_.find(image_id);
    if (it == keypoints_.end()) {
      it = keypoints_.emplace(image_id, database_.ReadKeypoints(image_id)).first;
    }
    return it->second;
  }

 private:
  const colmap::Database& database_;
  std::unordered_map<colmap::image_t, colmap::FeatureKeypoints> keypoints_;
};

}  // namespace

DatabaseViewGraph ReadViewGraph(const colmap::Database& database,
                                const parallel_sfm::ViewGraphOptions& options) {
  std::unordered_map<colmap::camera_t, double> camera_area;
  for (const colmap::Camera& camera : database.ReadAllCameras()) {
    camera_area[camera.CameraId()] =
        static_cast<double>(camera.Width()) * camera.Height();
  }
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> tvec_priors;
  std::unordered_map<colmap::image_t, int> vertex_of;
  std::vector<double> area;
  for (const colmap::Image& image : database.ReadAllImages()) {
    vertex_of[image.ImageId()] = static_cast<int>(names.size());
    names.push_back(image.Name());
    tvec_priors.push_back(image.TvecPrior());
    area.push_back(camera_area.at(image.CameraId()));
  }

  std::vector<colmap::image_pair_t> pair_ids;
  std::vector<colmap::TwoViewGeometry> geometries;
  database.ReadTwoViewGeometries(&pair_ids, &geometries);
  KeypointCache keypoints(database);
  std::vector<parallel_sfm::ViewGraphEdge> edges;
  size_t num_verified = 0;
  for (size_t i = 0; i < pair_ids.size(); ++i) {
    const auto& inliers = geometries[i].inlier_matches;
    if (inliers.empty()) continue;
    ++num_verified;
    // (Edges below min_num_inliers: the ViewGraph drops them, in one place.)
    colmap::image_t id1, id2;
    colmap::Database::PairIdToImagePair(pair_ids[i], &id1, &id2);
    // Pairs of images no longer in the database: COLMAP ignores them too.
    if (vertex_of.count(id1) == 0 || vertex_of.count(id2) == 0) continue;
    const auto& k1 = keypoints.Get(id1);
    const auto& k2 = keypoints.Get(id2);
    Points p1, p2;
    p1.reserve(inliers.size());
    p2.reserve(inliers.size());
    for (const colmap::FeatureMatch& m : inliers) {
      p1.emplace_back(k1[m.point2D_idx1].x, k1[m.point2D_idx1].y);
      p2.emplace_back(k2[m.point2D_idx2].x, k2[m.point2D_idx2].y);
    }
    parallel_sfm::ViewGraphEdge edge;
    edge.image1 = vertex_of.at(id1);
    edge.image2 = vertex_of.at(id2);
    edge.num_inliers = static_cast<int>(inliers.size());
    edge.overlap = parallel_sfm::OverlapWeight(p1, p2, area[edge.image1],
                                               area[edge.image2]);
    edges.push_back(edge);
  }
  return {parallel_sfm::ViewGraph(options, static_cast<int>(names.size()),
                                  std::move(edges)),
          std::move(names), std::move(tvec_priors), num_verified};
}

}  // namespace colmap_ext
