#include "colmap_ext/database/database_check.h"

#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "base/database.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

// A valid two-image database: 10 keypoints each, one verified pair.
std::string MakeDatabase(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name + ".db";
  fs::remove(path);
  colmap::Database db(path);
  colmap::Camera camera;
  camera.InitializeWithName("SIMPLE_RADIAL", 500, 640, 480);
  const colmap::camera_t camera_id = db.WriteCamera(camera);
  for (const char* image_name : {"a.jpg", "b.jpg"}) {
    colmap::Image image;
    image.SetName(image_name);
    image.SetCameraId(camera_id);
    const colmap::image_t id = db.WriteImage(image);
    db.WriteKeypoints(id, colmap::FeatureKeypoints(10, colmap::FeatureKeypoint(1, 2)));
    db.WriteDescriptors(id, colmap::FeatureDescriptors::Zero(10, 128));
  }
  colmap::TwoViewGeometry geometry;
  geometry.config = colmap::TwoViewGeometry::CALIBRATED;
  for (colmap::point2D_t i = 0; i < 10; ++i) geometry.inlier_matches.emplace_back(i, i);
  db.WriteMatches(1, 2, geometry.inlier_matches);
  db.WriteTwoViewGeometry(1, 2, geometry);
  return path;
}

void Sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db);
  sqlite3_close(db);
}

DatabaseCheckOptions AllChecks() {
  DatabaseCheckOptions options;
  options.access = DatabaseAccess::kWrite;
  options.check_keypoint_values = true;
  options.check_match_indices = true;
  return options;
}

// The message of CheckColmapDatabase's error ("" when it passes).
std::string CheckMessage(const std::string& path,
                         const DatabaseCheckOptions& options = AllChecks()) {
  try {
    CheckColmapDatabase(path, options);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(CheckColmapDatabase, ValidDatabasePasses) {
  EXPECT_EQ(CheckMessage(MakeDatabase("valid")), "");
}

struct Fault {
  const char* name;
  const char* sql;
  const char* message;  // part of the error
};

class BadRow : public ::testing::TestWithParam<Fault> {};

TEST_P(BadRow, NamesTheRow) {
  const std::string path = MakeDatabase(GetParam().name);
  Sql(path, GetParam().sql);
  const std::string message = CheckMessage(path);
  EXPECT_NE(message.find(GetParam().message), std::string::npos) << message;
}

INSTANTIATE_TEST_SUITE_P(
    Faults, BadRow,
    ::testing::Values(
        Fault{"kp_truncated",
              "UPDATE keypoints SET data = substr(data, 1, 17) WHERE image_id = 2",
              "image 'b.jpg' (image_id 2): the keypoint blob has 17 bytes"},
        Fault{"kp_cols", "UPDATE keypoints SET cols = 5 WHERE image_id = 1",
              "image 'a.jpg' (image_id 1): keypoints have 5 columns"},
        Fault{"kp_nan",
              "UPDATE keypoints SET data = CAST(zeroblob(24) || x'0000c07f' "
              "|| substr(data, 29) AS BLOB) WHERE image_id = 2",
              "image 'b.jpg' (image_id 2): keypoint 1 is not finite"},
        Fault{"desc_rows", "UPDATE descriptors SET rows = 9 WHERE image_id = 1",
              "image 'a.jpg' (image_id 1): the descriptor blob has 1280 bytes"},
        Fault{"desc_cols", "UPDATE descriptors SET cols = 64 WHERE image_id = 1",
              "descriptors have 64 columns"},
        Fault{"desc_fewer",
              "UPDATE descriptors SET rows = 9, data = substr(data, 1, 1152) "
              "WHERE image_id = 2",
              "image 'b.jpg' (image_id 2) has 9 descriptors but 10 keypoints"},
        Fault{"camera_missing", "UPDATE images SET camera_id = 7 WHERE image_id = 2",
              "uses camera 7, which is not in the cameras table"},
        Fault{"camera_model", "UPDATE cameras SET model = 42",
              "camera 1 has the unknown camera model id 42"},
        Fault{"camera_params", "UPDATE cameras SET params = substr(params, 1, 8)",
              "camera 1 has 8 bytes of parameters, its model needs 32"},
        Fault{"tvg_rows", "UPDATE two_view_geometries SET rows = 11",
              "pair image 'a.jpg' (image_id 1) - image 'b.jpg' (image_id 2) in "
              "two_view_geometries: the match blob has 80 bytes"},
        Fault{"tvg_F", "UPDATE two_view_geometries SET F = zeroblob(64)",
              "two-view geometry F has 64 bytes"},
        Fault{"tvg_index",
              "UPDATE two_view_geometries SET data = CAST(substr(data, 1, 72) "
              "|| x'0A00000001000000' AS BLOB)",
              "inlier match 9 (10, 1) names a keypoint beyond"},
        Fault{"matches_cols", "UPDATE matches SET cols = 3",
              "in matches has 3 columns"},
        Fault{"schema_39",
              "CREATE TABLE i2 (image_id INTEGER PRIMARY KEY, name TEXT, "
              "camera_id INTEGER); INSERT INTO i2 SELECT image_id, name, "
              "camera_id FROM images; DROP TABLE images; ALTER TABLE i2 RENAME "
              "TO images",
              "table 'images' has no column 'prior_qw'"},
        Fault{"user_version", "PRAGMA user_version = 3900",
              "was written by a newer COLMAP (user_version 3900"},
        Fault{"no_table", "DROP TABLE matches", "no table 'matches'"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(CheckColmapDatabase, OrphanRowsOnlyWarn) {
  const std::string path = MakeDatabase("orphans");
  Sql(path, "INSERT INTO keypoints SELECT 77, rows, cols, data FROM keypoints "
            "WHERE image_id = 1");
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(CheckMessage(path), "");
  EXPECT_NE(::testing::internal::GetCapturedStderr().find(
                "1 feature or match row(s) of images that are not in its"),
            std::string::npos);
}

TEST(CheckColmapDatabase, KeypointValuesOnlyWhenAsked) {
  const std::string path = MakeDatabase("nan_unchecked");
  Sql(path, "UPDATE keypoints SET data = CAST(x'0000c07f' || substr(data, 5) "
            "AS BLOB)");
  DatabaseCheckOptions options;
  EXPECT_EQ(CheckMessage(path, options), "");
  options.check_keypoint_values = true;
  EXPECT_NE(CheckMessage(path, options).find("not finite"), std::string::npos);
}

TEST(CheckColmapDatabase, LockedDatabaseWaitsThenFails) {
  const std::string path = MakeDatabase("locked");
  sqlite3* holder = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &holder), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(holder, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr),
            SQLITE_OK);
  DatabaseCheckOptions options;
  options.access = DatabaseAccess::kWrite;
  options.lock_timeout = 0.5;
  const auto start = std::chrono::steady_clock::now();
  const std::string message = CheckMessage(path, options);
  const double waited = std::chrono::duration<double>(
                            std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(message.find("is locked by another process"), std::string::npos)
      << message;
  EXPECT_GE(waited, 0.4);
  // Readers are not blocked by a writer in WAL mode (COLMAP's journal mode).
  options.access = DatabaseAccess::kRead;
  EXPECT_EQ(CheckMessage(path, options), "");
  sqlite3_exec(holder, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(holder);
  options.access = DatabaseAccess::kWrite;
  EXPECT_EQ(CheckMessage(path, options), "");
}

TEST(CheckColmapDatabase, MissingAndForeignFiles) {
  EXPECT_NE(CheckMessage(::testing::TempDir() + "/none.db").find("does not exist"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(::testing::TempDir() + "/none.db"));
  const std::string text = ::testing::TempDir() + "/text.db";
  { std::ofstream(text) << "not a database, just some text of some length\n"; }
  EXPECT_NE(CheckMessage(text).find("is not an SQLite database"),
            std::string::npos);
}

}  // namespace
}  // namespace colmap_ext
