#include "parallel_sfm/tie_points.h"

#include <algorithm>
#include <unordered_map>
#include <vector>

#include "util/logging.h"

namespace colmap_ext {
namespace parallel_sfm {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool TiePointOptions::Check() const {
  CHECK_OPTION_GT(max_reproj_error, 0.0);
  CHECK_OPTION_GE(min_track_length, 2);
  CHECK_OPTION_GE(grid_size, 1);
  CHECK_OPTION_GE(max_points_per_image, 1);
  CHECK_OPTION_GE(min_points_per_image, 0);
  return true;
}

namespace {

struct Occupancy {
  std::vector<int> cells;
  int total = 0;
};

class Selector {
 public:
  Selector(const colmap::Reconstruction& r, const TiePointOptions& o)
      : reconstruction_(r), options_(o) {
    const int cells = o.grid_size * o.grid_size;
    per_cell_ = std::max(1, o.max_points_per_image / cells);
  }

  // Takes the point if one of its images has fewer than `minimum` points.
  void OfferBelow(const colmap::point3D_t point3D_id, const int minimum) {
    for (const auto& el : reconstruction_.Point3D(point3D_id).Track().Elements()) {
      if (Of(el.image_id).total < minimum) {
        Take(point3D_id);
        return;
      }
    }
  }

  // Takes the point if all of its observations land in free space.
  void Offer(const colmap::point3D_t point3D_id) {
    const colmap::Point3D& point = reconstruction_.Point3D(point3D_id);
    // Every observation must land in a cell with room: that spreads the
    // points over each image and caps each image at cells x per-cell quota.
    for (const auto& el : point.Track().Elements()) {
      const Occupancy& occ = Of(el.image_id);
      if (occ.total >= options_.max_points_per_image ||
          occ.cells[Cell(el.image_id, el.point2D_idx)] >= per_cell_) {
        return;
      }
    }
    Take(point3D_id);
  }

  // True when the observation's cell holds no tie point yet.
  bool InEmptyCell(const colmap::TrackElement& el) {
    return Of(el.image_id).cells[Cell(el.image_id, el.point2D_idx)] == 0;
  }

  std::unordered_set<colmap::point3D_t> Selected() { return selected_; }

 private:
  void Take(const colmap::point3D_t point3D_id) {
    if (!selected_.insert(point3D_id).second) return;
    for (const auto& el : reconstruction_.Point3D(point3D_id).Track().Elements()) {
      Occupancy& occ = Of(el.image_id);
      ++occ.total;
      ++occ.cells[Cell(el.image_id, el.point2D_idx)];
    }
  }

  Occupancy& Of(const colmap::image_t image_id) {
    auto it = occupancy_.find(image_id);
    if (it == occupancy_.end()) {
      Occupancy occ;
      occ.cells.assign(options_.grid_size * options_.grid_size, 0);
      it = occupancy_.emplace(image_id, std::move(occ)).first;
    }
    return it->second;
  }

  int Cell(const colmap::image_t image_id, const colmap::point2D_t idx) const {
    const colmap::Image& image = reconstruction_.Image(image_id);
    const colmap::Camera& camera = reconstruction_.Camera(image.CameraId());
    const Eigen::Vector2d& xy = image.Point2D(idx).XY();
    const int g = options_.grid_size;
    const int cx = std::clamp(static_cast<int>(xy.x() * g / camera.Width()), 0, g - 1);
    const int cy = std::clamp(static_cast<int>(xy.y() * g / camera.Height()), 0, g - 1);
    return cy * g + cx;
  }

  const colmap::Reconstruction& reconstruction_;
  const TiePointOptions& options_;
  int per_cell_ = 1;
  std::unordered_map<colmap::image_t, Occupancy> occupancy_;
  std::unordered_set<colmap::point3D_t> selected_;
};

}  // namespace

std::unordered_set<colmap::point3D_t> SelectTiePoints(
    const colmap::Reconstruction& reconstruction,
    const TiePointOptions& options) {
  CHECK(options.Check());
  struct Candidate {
    colmap::point3D_t id;
    size_t track_length;
    double error;
  };
  std::vector<Candidate> candidates, short_tracks;
  for (const auto& [id, point] : reconstruction.Points3D()) {
    if (point.Error() > options.max_reproj_error) continue;
    const size_t length = point.Track().Length();
    if (length >= static_cast<size_t>(options.min_track_length)) {
      candidates.push_back({id, length, point.Error()});
    } else if (length >= 2) {
      short_tracks.push_back({id, length, point.Error()});
    }
  }
  const auto better = [](const Candidate& a, const Candidate& b) {
    if (a.track_length != b.track_length) return a.track_length > b.track_length;
    if (a.error != b.error) return a.error < b.error;
    return a.id < b.id;
  };
  std::sort(candidates.begin(), candidates.end(), better);
  std::sort(short_tracks.begin(), short_tracks.end(), better);
  Selector selector(reconstruction, options);
  for (const Candidate& c : candidates) selector.Offer(c.id);
  for (const Candidate& c : short_tracks) {
    for (const auto& el : reconstruction.Point3D(c.id).Track().Elements()) {
      if (selector.InEmptyCell(el)) {
        selector.Offer(c.id);
        break;
      }
    }
  }
  for (const auto* list : {&candidates, &short_tracks}) {
    for (const Candidate& c : *list) {
      selector.OfferBelow(c.id, options.min_points_per_image);
    }
  }
  return selector.Selected();
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
