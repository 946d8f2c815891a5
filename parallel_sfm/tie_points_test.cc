#include "parallel_sfm/tie_points.h"

#include <unordered_map>

#include <gtest/gtest.h>

#include "parallel_sfm/synthetic_scene_test_util.h"

namespace colmap_ext {
namespace parallel_sfm {
namespace {

TEST(TiePoints, CapCoverageAndErrorFilter) {
  const testing::SyntheticScene scene(3, 5, 20000, 5);
  std::set<int> all;
  for (int i = 0; i < scene.NumImages(); ++i) all.insert(i);
  colmap::Reconstruction model = scene.Model(all);
  // Mark some points as badly reprojected.
  size_t k = 0;
  std::set<colmap::point3D_t> bad;
  for (const auto id : model.Point3DIds()) {
    model.Point3D(id).SetError(k++ % 10 == 0 ? 5.0 : 0.3);
    if (model.Point3D(id).Error() > 2.0) bad.insert(id);
  }
  TiePointOptions options;
  options.max_points_per_image = 256;
  options.grid_size = 4;
  const auto selected = SelectTiePoints(model, options);
  EXPECT_LT(selected.size(), model.NumPoints3D() / 2);
  std::unordered_map<colmap::image_t, int> per_image;
  std::unordered_map<colmap::image_t, std::set<int>> cells;
  for (const auto id : selected) {
    EXPECT_EQ(bad.count(id), 0u);
    for (const auto& el : model.Point3D(id).Track().Elements()) {
      ++per_image[el.image_id];
      const auto& xy = model.Image(el.image_id).Point2D(el.point2D_idx).XY();
      cells[el.image_id].insert(int(xy.y() / 120) * 4 + int(xy.x() / 160));
    }
  }
  for (const auto image_id : model.RegImageIds()) {
    // Capped (a point taken for one image may add an observation to a full
    // one, so allow a track's worth over), and covering most cells.
    EXPECT_GT(per_image[image_id], 30);
    EXPECT_LE(per_image[image_id], 256 + 20);
    EXPECT_GE(cells[image_id].size(), 12u);
  }
}

TEST(TiePoints, PrefersLongTracks) {
  const testing::SyntheticScene scene(1, 6, 4000, 6);
  colmap::Reconstruction model = scene.Model({0, 1, 2, 3, 4, 5});
  TiePointOptions options;
  options.max_points_per_image = 64;
  options.grid_size = 1;
  const auto selected = SelectTiePoints(model, options);
  double mean_selected = 0, mean_all = 0;
  for (const auto id : selected) mean_selected += model.Point3D(id).Track().Length();
  for (const auto& [id, p] : model.Points3D()) mean_all += p.Track().Length();
  EXPECT_GT(mean_selected / selected.size(), mean_all / model.NumPoints3D());
}

TEST(TiePointOptions, Check) {
  TiePointOptions options;
  EXPECT_TRUE(options.Check());
  options.min_track_length = 1;
  EXPECT_FALSE(options.Check());
  options = TiePointOptions();
  options.grid_size = 0;
  EXPECT_FALSE(options.Check());
  options = TiePointOptions();
  options.max_reproj_error = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
