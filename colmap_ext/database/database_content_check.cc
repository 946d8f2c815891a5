#include "colmap_ext/database/database_content_check.h"

#include <cmath>
#include <cstring>
#include <iostream>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "base/camera_models.h"
#include "base/database.h"

namespace colmap_ext {
namespace {

constexpr char kReextract[] =
    "; extract its features again (delete its rows from keypoints and "
    "descriptors, then run colmap feature_extractor) or remove the image";
constexpr char kRematch[] =
    "; delete the pair's rows from matches and two_view_geometries and run "
    "the matcher again (it matches only the missing pairs)";

int64_t Column(sqlite3_stmt* stmt, const int column) {
  return sqlite3_column_int64(stmt, column);
}

class ContentChecker {
 public:
  ContentChecker(const std::string& path, const ContentCheckOptions& options,
                 SqliteConnection* db)
      : path_(path), options_(options), db_(db) {}

  void Run() {
    CheckCameras();
    CheckImages();
    CheckKeypoints();
    CheckDescriptors();
    CheckPairs("matches", kMatchesSql);
    CheckPairs("two_view_geometries", options_.match_indices
                                          ? kGeometriesWithDataSql
                                          : kGeometriesSql);
    if (num_orphan_rows_ > 0) {
      std::cerr << "WARNING: " << path_ << " has " << num_orphan_rows_
                << " feature or match row(s) of images that are not in its "
                   "images table; they are ignored, as COLMAP ignores them."
                << std::endl;
    }
  }

 private:
  static constexpr const char* kMatchesSql =
      "SELECT pair_id, rows, cols, length(data) FROM matches";
  static constexpr const char* kGeometriesSql =
      "SELECT pair_id, rows, cols, length(data), length(F), length(E), "
      "length(H), length(qvec), length(tvec) FROM two_view_geometries";
  static constexpr const char* kGeometriesWithDataSql =
      "SELECT pair_id, rows, cols, length(data), length(F), length(E), "
      "length(H), length(qvec), length(tvec), data FROM two_view_geometries";

  [[noreturn]] void Fail(const std::string& what, const char* fix) const {
    throw std::runtime_error(path_ + ": " + what + fix);
  }

  void Query(const std::string& table, const std::string& sql,
             const std::function<void(sqlite3_stmt*)>& row) {
    if (db_->ForEachRow(sql, row) != SQLITE_DONE) {
      throw std::runtime_error("cannot read table " + table + " of " + path_ +
                               ": " + db_->LastError());
    }
  }

  std::string Image(const int64_t image_id) const {
    return "image '" + names_.at(image_id) + "' (image_id " +
           std::to_string(image_id) + ")";
  }

  void CheckCameras() {
    Query("cameras",
          "SELECT camera_id, model, width, height, length(params) FROM cameras",
          [&](sqlite3_stmt* s) {
            const std::string camera = "camera " + std::to_string(Column(s, 0));
            const int64_t model = Column(s, 1);
            if (!colmap::ExistsCameraModelWithId(static_cast<int>(model))) {
              Fail(camera + " has the unknown camera model id " +
                       std::to_string(model),
                   "; set a COLMAP 3.8 model (0-10) in its row");
            }
            const int64_t expected =
                8 * colmap::CameraModelNumParams(static_cast<int>(model));
            if (Column(s, 4) != expected) {
              Fail(camera + " has " + std::to_string(Column(s, 4)) +
                       " bytes of parameters, its model needs " +
                       std::to_string(expected),
                   "; write its parameters again (colmap feature_extractor)");
            }
            if (Column(s, 2) <= 0 || Column(s, 3) <= 0) {
              Fail(camera + " has no valid image size", "; set width and height");
            }
            cameras_.insert(Column(s, 0));
          });
  }

  void CheckImages() {
    Query("images", "SELECT image_id, name, camera_id FROM images",
          [&](sqlite3_stmt* s) {
            const int64_t image_id = Column(s, 0);
            names_[image_id] = ColumnText(s, 1);
            if (cameras_.count(Column(s, 2)) == 0) {
              Fail(Image(image_id) + " uses camera " +
                       std::to_string(Column(s, 2)) +
                       ", which is not in the cameras table",
                   "; give it an existing camera_id or extract its features "
                   "again");
            }
          });
  }

  bool IsOrphan(const int64_t image_id) {
    if (names_.count(image_id) > 0) return false;
    ++num_orphan_rows_;
    return true;
  }

  void CheckBlobSize(const std::string& what, const int64_t rows,
                     const int64_t cols, const int64_t bytes,
                     const int64_t scalar_size, const char* fix) const {
    if (rows < 0 || rows > (int64_t{1} << 31) || rows * cols * scalar_size != bytes) {
      Fail(what + " blob has " + std::to_string(bytes) + " bytes but its " +
               std::to_string(rows) + " rows x " + std::to_string(cols) +
               " columns need " + std::to_string(rows * cols * scalar_size),
           fix);
    }
  }

  void CheckKeypointValues(const int64_t image_id, sqlite3_stmt* s) {
    const auto* values = static_cast<const float*>(sqlite3_column_blob(s, 4));
    const int num_values = sqlite3_column_bytes(s, 4) / 4;
    for (int i = 0; i < num_values; ++i) {
      float value;
      std::memcpy(&value, values + i, sizeof(value));
      if (!std::isfinite(value)) {
        Fail(Image(image_id) + ": keypoint " +
                 std::to_string(i / Column(s, 2)) + " is not finite (" +
                 std::to_string(value) + ")",
             kReextract);
      }
    }
  }

  void CheckKeypoints() {
    const std::string sql = options_.keypoint_values
        ? "SELECT image_id, rows, cols, length(data), data FROM keypoints"
        : "SELECT image_id, rows, cols, length(data) FROM keypoints";
    Query("keypoints", sql, [&](sqlite3_stmt* s) {
      const int64_t image_id = Column(s, 0);
      if (IsOrphan(image_id)) return;
      const int64_t cols = Column(s, 2);
      if (cols != 2 && cols != 4 && cols != 6) {
        Fail(Image(image_id) + ": keypoints have " + std::to_string(cols) +
                 " columns, COLMAP writes 2, 4 or 6",
             kReextract);
      }
      CheckBlobSize(Image(image_id) + ": the keypoint", Column(s, 1), cols,
                    Column(s, 3), 4, kReextract);
      num_keypoints_[image_id] = Column(s, 1);
      if (options_.keypoint_values) CheckKeypointValues(image_id, s);
    });
  }

  void CheckDescriptors() {
    Query("descriptors",
          "SELECT image_id, rows, cols, length(data) FROM descriptors",
          [&](sqlite3_stmt* s) {
            const int64_t image_id = Column(s, 0);
            if (IsOrphan(image_id)) return;
            if (Column(s, 2) != 128) {
              Fail(Image(image_id) + ": descriptors have " +
                       std::to_string(Column(s, 2)) +
                       " columns, SIFT descriptors have 128",
                   kReextract);
            }
            CheckBlobSize(Image(image_id) + ": the descriptor", Column(s, 1),
                          128, Column(s, 3), 1, kReextract);
            const auto kp = num_keypoints_.find(image_id);
            const int64_t num_keypoints = kp == num_keypoints_.end() ? 0 : kp->second;
            if (Column(s, 1) != num_keypoints) {
              Fail(Image(image_id) + " has " + std::to_string(Column(s, 1)) +
                       " descriptors but " + std::to_string(num_keypoints) +
                       " keypoints",
                   kReextract);
            }
          });
  }

  void CheckInlierIndices(const std::string& pair, const int64_t id1,
                          const int64_t id2, sqlite3_stmt* s) {
    const auto* data = static_cast<const uint32_t*>(sqlite3_column_blob(s, 9));
    const int64_t rows = Column(s, 1);
    const int64_t n1 = num_keypoints_[id1], n2 = num_keypoints_[id2];
    for (int64_t r = 0; r < rows; ++r) {
      uint32_t idx[2];
      std::memcpy(idx, data + 2 * r, sizeof(idx));
      if (idx[0] >= n1 || idx[1] >= n2) {
        Fail(pair + ": inlier match " + std::to_string(r) + " (" +
                 std::to_string(idx[0]) + ", " + std::to_string(idx[1]) +
                 ") names a keypoint beyond the images' " + std::to_string(n1) +
                 " and " + std::to_string(n2),
             kRematch);
      }
    }
  }

  void CheckGeometryBlobs(const std::string& pair, sqlite3_stmt* s) const {
    static const char* kNames[] = {"F", "E", "H", "qvec", "tvec"};
    static const int64_t kBytes[] = {72, 72, 72, 32, 24};
    for (int i = 0; i < 5; ++i) {
      const int64_t bytes = Column(s, 4 + i);
      if (bytes != 0 && bytes != kBytes[i]) {
        Fail(pair + ": two-view geometry " + kNames[i] + " has " +
                 std::to_string(bytes) + " bytes, COLMAP writes " +
                 std::to_string(kBytes[i]),
             kRematch);
      }
    }
  }

  void CheckPairs(const std::string& table, const char* sql) {
    const bool geometries = table == "two_view_geometries";
    Query(table, sql, [&](sqlite3_stmt* s) {
      colmap::image_t id1, id2;
      colmap::Database::PairIdToImagePair(
          static_cast<colmap::image_pair_t>(Column(s, 0)), &id1, &id2);
      if (IsOrphan(id1) || IsOrphan(id2)) return;
      const std::string pair = "pair " + Image(id1) + " - " + Image(id2) +
                               " in " + table;
      if (Column(s, 1) > 0 && Column(s, 2) != 2) {
        Fail(pair + " has " + std::to_string(Column(s, 2)) +
                 " columns, COLMAP writes 2",
             kRematch);
      }
      CheckBlobSize(pair + ": the match", Column(s, 1), Column(s, 2),
                    Column(s, 3), 4, kRematch);
      if (!geometries) return;
      CheckGeometryBlobs(pair, s);
      if (options_.match_indices) CheckInlierIndices(pair, id1, id2, s);
    });
  }

  const std::string& path_;
  const ContentCheckOptions& options_;
  SqliteConnection* db_;
  std::unordered_set<int64_t> cameras_;
  std::unordered_map<int64_t, std::string> names_;
  std::unordered_map<int64_t, int64_t> num_keypoints_;
  size_t num_orphan_rows_ = 0;
};

}  // namespace

void CheckDatabaseContent(const std::string& path,
                          const ContentCheckOptions& options,
                          SqliteConnection* db) {
  ContentChecker(path, options, db).Run();
}

}  // namespace colmap_ext
