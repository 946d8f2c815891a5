#include "colmap_ext/database_check.h"

#include <sqlite3.h>

#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>

namespace colmap_ext {
namespace {

struct SqliteCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};

}  // namespace

void CheckColmapDatabase(const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) {
    throw std::runtime_error(
        "database " + path +
        " does not exist; create it with `colmap feature_extractor "
        "--database_path " + path + " --image_path IMAGES`");
  }
  if (!fs::is_regular_file(path)) {
    throw std::runtime_error("database path " + path + " is not a file");
  }
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY,
                                 nullptr);
  std::unique_ptr<sqlite3, SqliteCloser> db(raw);
  if (rc != SQLITE_OK) {
    throw std::runtime_error("cannot open " + path + " read-only: " +
                             sqlite3_errstr(rc));
  }
  std::set<std::string> tables;
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db.get(),
                         "SELECT name FROM sqlite_master WHERE type='table'",
                         -1, &stmt, nullptr) != SQLITE_OK) {
    throw std::runtime_error(path + " is not an SQLite database (" +
                             sqlite3_errmsg(db.get()) +
                             "); pass the database.db that COLMAP created");
  }
  int step;
  while ((step = sqlite3_step(stmt)) == SQLITE_ROW) {
    tables.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)));
  }
  sqlite3_finalize(stmt);
  if (step != SQLITE_DONE) {
    throw std::runtime_error(path + " is not a readable SQLite database (" +
                             sqlite3_errmsg(db.get()) + ")");
  }
  for (const char* table : {"cameras", "images", "keypoints", "descriptors",
                            "matches", "two_view_geometries"}) {
    if (tables.count(table) == 0) {
      throw std::runtime_error(
          path + " is not a COLMAP database (no table '" + table +
          "'); pass the database.db that `colmap feature_extractor` created");
    }
  }
}

}  // namespace colmap_ext
