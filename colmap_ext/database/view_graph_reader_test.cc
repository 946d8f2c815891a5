#include "colmap_ext/database/view_graph_reader.h"

#include <filesystem>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

// `n` keypoints on a grid over the w x h image, inlier i <-> i.
void WriteGeometry(colmap::Database* db, colmap::image_t a, colmap::image_t b,
                   int n) {
  colmap::TwoViewGeometry geometry;
  geometry.config = colmap::TwoViewGeometry::CALIBRATED;
  for (int i = 0; i < n; ++i) geometry.inlier_matches.emplace_back(i, i);
  db->WriteTwoViewGeometry(a, b, geometry);
}

class ViewGraphReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = ::testing::TempDir() + "/view_graph_reader.db";
    for (const char* suffix : {"", "-wal", "-shm"}) {
      std::filesystem::remove(path_ + suffix);
    }
    db_ = std::make_unique<colmap::Database>(path_);
    colmap::Camera camera;
    camera.InitializeWithName("SIMPLE_RADIAL", 500, 100, 100);
    const colmap::camera_t camera_id = db_->WriteCamera(camera);
    colmap::FeatureKeypoints grid;
    for (int y = 0; y < 10; ++y) {
      for (int x = 0; x < 10; ++x) grid.emplace_back(10 * x + 5, 10 * y + 5);
    }
    for (const char* name : {"a.jpg", "b.jpg", "c.jpg", "d.jpg"}) {
      colmap::Image image;
      image.SetName(name);
      image.SetCameraId(camera_id);
      db_->WriteKeypoints(db_->WriteImage(image), grid);
    }
  }

  std::string path_;
  std::unique_ptr<colmap::Database> db_;
};

TEST_F(ViewGraphReaderTest, OneEdgePerPairWithEnoughInliers) {
  WriteGeometry(db_.get(), 1, 2, 100);  // every keypoint: overlap 1
  WriteGeometry(db_.get(), 3, 2, 30);   // stored as (2, 3)
  WriteGeometry(db_.get(), 1, 4, 5);    // below min_num_inliers 15
  db_->WriteTwoViewGeometry(1, 3, colmap::TwoViewGeometry());  // failed
  const DatabaseViewGraph view_graph =
      ReadViewGraph(*db_, parallel_sfm::ViewGraphOptions());
  EXPECT_EQ(view_graph.image_names,
            (std::vector<std::string>{"a.jpg", "b.jpg", "c.jpg", "d.jpg"}));
  EXPECT_EQ(view_graph.num_verified_pairs, 3u);  // with any inlier
  const auto& edges = view_graph.graph.Edges();
  ASSERT_EQ(edges.size(), 2u);
  for (const auto& edge : edges) {
    const std::pair<int, int> images(std::min(edge.image1, edge.image2),
                                     std::max(edge.image1, edge.image2));
    if (images == std::make_pair(0, 1)) {
      EXPECT_EQ(edge.num_inliers, 100);
      EXPECT_NEAR(edge.overlap, 0.81, 0.01);  // hull of the grid / image area
    } else {
      EXPECT_EQ(images, std::make_pair(1, 2));
      EXPECT_EQ(edge.num_inliers, 30);
      EXPECT_LT(edge.overlap, 0.81);
    }
  }
}

TEST_F(ViewGraphReaderTest, MinNumInliersDecidesTheEdges) {
  WriteGeometry(db_.get(), 1, 2, 100);
  WriteGeometry(db_.get(), 1, 4, 5);
  parallel_sfm::ViewGraphOptions options;
  options.min_num_inliers = 5;
  EXPECT_EQ(ReadViewGraph(*db_, options).graph.Edges().size(), 2u);
  options.min_num_inliers = 101;
  EXPECT_TRUE(ReadViewGraph(*db_, options).graph.Edges().empty());
}

TEST_F(ViewGraphReaderTest, NeverWritesTheDatabase) {
  WriteGeometry(db_.get(), 1, 2, 100);
  db_->Close();
  const auto before = std::filesystem::last_write_time(path_);
  const auto size = std::filesystem::file_size(path_);
  {
    colmap::Database db(path_);
    (void)ReadViewGraph(db, parallel_sfm::ViewGraphOptions());
  }
  EXPECT_EQ(std::filesystem::file_size(path_), size);
  EXPECT_EQ(std::filesystem::last_write_time(path_), before);
}

}  // namespace
}  // namespace colmap_ext
