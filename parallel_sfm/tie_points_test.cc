#include "parallel_sfm/tie_points.h"

#include <unordered_map>

#include <gtest/gtest.h>

#include "parallel_sfm/synthetic_scene_test_util.h"

namespace colmap_ext {
namespace parallel_sfm {
namespace {

// A synthetic 3 x 5 block whose every tenth point reprojects badly (5 px;
// the others 0.3 px).
colmap::Reconstruction ModelWithBadPoints() {
  const testing::SyntheticScene scene(3, 5, 20000, 5);
  std::set<int> all;
  for (int i = 0; i < scene.NumImages(); ++i) all.insert(i);
  colmap::Reconstruction model = scene.Model(all);
  size_t k = 0;
  for (const auto id : model.Point3DIds()) {
    model.Point3D(id).SetError(k++ % 10 == 0 ? 5.0 : 0.3);
  }
  return model;
}

TEST(TiePoints, CapCoverageAndErrorFilter) {
  colmap::Reconstruction model = ModelWithBadPoints();
  std::set<colmap::point3D_t> bad;
  for (const auto id : model.Point3DIds()) {
    if (model.Point3D(id).Error() > 2.0) bad.insert(id);
  }
  TiePointOptions options;
  options.max_reproj_error = 2.0;
  options.max_points_per_image = 256;
  options.grid_size = 4;
  const auto selected = SelectTiePoints(model, options);
  EXPECT_LT(selected.size(), model.NumPoints3D() / 2);
  std::unordered_map<colmap::image_t, int> per_image;
  std::unordered_map<colmap::image_t, std::set<int>> cells, usable_cells;
  const auto cell_of = [&](const colmap::TrackElement& el) {
    const auto& xy = model.Image(el.image_id).Point2D(el.point2D_idx).XY();
    return int(xy.y() / 120) * 4 + int(xy.x() / 160);
  };
  for (const auto& [id, point] : model.Points3D()) {
    if (bad.count(id)) continue;
    for (const auto& el : point.Track().Elements()) {
      usable_cells[el.image_id].insert(cell_of(el));
    }
  }
  for (const auto id : selected) {
    EXPECT_EQ(bad.count(id), 0u);
    for (const auto& el : model.Point3D(id).Track().Elements()) {
      ++per_image[el.image_id];
      cells[el.image_id].insert(cell_of(el));
    }
  }
  for (const auto image_id : model.RegImageIds()) {
    // Capped, and spread over the image.
    EXPECT_GT(per_image[image_id], 30);
    EXPECT_LE(per_image[image_id], 256);
    // Spread: tie points in at least 80 % of the cells that have any usable
    // point at all (corner images see the outer cells alone).
    EXPECT_GE(cells[image_id].size() * 10, usable_cells[image_id].size() * 8)
        << "image " << image_id;
  }
}

// By default no error limit (the refinement selects before the clusters'
// cameras agree): a badly reprojected point may be taken, but only after
// the well reprojected ones of its track length.
TEST(TiePoints, DefaultsLimitNoErrorButPreferLowErrors) {
  const colmap::Reconstruction model = ModelWithBadPoints();
  TiePointOptions options;
  options.min_points_per_image = 0;
  options.grid_size = 1;
  options.max_points_per_image = static_cast<int>(model.NumPoints3D());
  size_t bad = 0;
  for (const auto id : SelectTiePoints(model, options)) {
    bad += model.Point3D(id).Error() > 2.0;
  }
  EXPECT_GT(bad, 0u);
  // One in ten points reprojects badly; capped, far fewer of those taken.
  options.max_points_per_image = 64;
  const auto capped = SelectTiePoints(model, options);
  size_t capped_bad = 0;
  for (const auto id : capped) capped_bad += model.Point3D(id).Error() > 2.0;
  EXPECT_LT(capped_bad * 40, capped.size());
}

TEST(TiePoints, EveryImageGetsItsMinimum) {
  const testing::SyntheticScene scene(3, 5, 20000, 7);
  std::set<int> all;
  for (int i = 0; i < scene.NumImages(); ++i) all.insert(i);
  const colmap::Reconstruction model = scene.Model(all);
  TiePointOptions options;
  options.max_points_per_image = 16;  // caps would starve some images
  options.grid_size = 2;
  options.min_points_per_image = 40;
  std::unordered_map<colmap::image_t, int> per_image;
  for (const auto id : SelectTiePoints(model, options)) {
    for (const auto& el : model.Point3D(id).Track().Elements()) ++per_image[el.image_id];
  }
  for (const auto image_id : model.RegImageIds()) {
    EXPECT_GE(per_image[image_id], 40) << "image " << image_id;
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
  options = TiePointOptions();
  options.min_points_per_image = -1;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace parallel_sfm
}  // namespace colmap_ext
