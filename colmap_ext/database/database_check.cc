#include "colmap_ext/database/database_check.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>
#include <vector>

#include "base/database.h"
#include "colmap_ext/database/database_content_check.h"
#include "colmap_ext/database/sqlite_connection.h"
#include "util/misc.h"
#include "util/timer.h"
#include "util/version.h"

namespace colmap_ext {
namespace {

// COLMAP 3.8's tables and the columns its Database reads.
const std::map<std::string, std::vector<std::string>>& Schema38() {
  static const std::map<std::string, std::vector<std::string>> schema = {
      {"cameras",
       {"camera_id", "model", "width", "height", "params", "prior_focal_length"}},
      {"images",
       {"image_id", "name", "camera_id", "prior_qw", "prior_qx", "prior_qy",
        "prior_qz", "prior_tx", "prior_ty", "prior_tz"}},
      {"keypoints", {"image_id", "rows", "cols", "data"}},
      {"descriptors", {"image_id", "rows", "cols", "data"}},
      {"matches", {"pair_id", "rows", "cols", "data"}},
      {"two_view_geometries",
       {"pair_id", "rows", "cols", "data", "config", "F", "E", "H", "qvec",
        "tvec"}}};
  return schema;
}

void CheckExists(const std::string& path) {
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
}

std::string LockedMessage(const std::string& path, const double timeout) {
  return "database " + path + " is locked by another process (a COLMAP GUI, "
         "an sqlite3 shell, another matcher?) and stayed locked for " +
         std::to_string(static_cast<int>(timeout)) +
         " s; close that program and run the command again, or wait longer "
         "with a higher lock_timeout option";
}

// SQLite's result of the first read, turned into what the user can do.
void ThrowForFailedRead(const std::string& path, const int rc,
                        const SqliteConnection& db, const double timeout) {
  if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) {
    throw std::runtime_error(LockedMessage(path, timeout));
  }
  if (rc == SQLITE_CANTOPEN || rc == SQLITE_READONLY) {
    throw std::runtime_error(
        "cannot read " + path + " (" + db.LastError() +
        "): COLMAP databases use SQLite's WAL mode, which needs to create " +
        path + "-wal and " + path + "-shm beside it; is its folder read-only? "
        "Copy the database to a writable folder");
  }
  const char* what = rc == SQLITE_NOTADB ? " is not an SQLite database ("
                                         : " is not a readable SQLite database (";
  throw std::runtime_error(path + what +
                           db.LastError() +
                           "); pass the database.db that COLMAP created");
}

std::set<std::string> ReadTables(const std::string& path, SqliteConnection* db,
                                 const double timeout) {
  std::set<std::string> tables;
  const int rc = db->ForEachRow(
      "SELECT name FROM sqlite_master WHERE type='table'",
      [&](sqlite3_stmt* stmt) { tables.insert(ColumnText(stmt, 0)); });
  if (rc != SQLITE_DONE) ThrowForFailedRead(path, rc, *db, timeout);
  return tables;
}

void CheckSchema(const std::string& path, const std::set<std::string>& tables,
                 SqliteConnection* db) {
  for (const auto& [table, columns] : Schema38()) {
    if (tables.count(table) == 0) {
      throw std::runtime_error(
          path + " is not a COLMAP database (no table '" + table +
          "'); pass the database.db that `colmap feature_extractor` created");
    }
    std::set<std::string> present;
    (void)db->ForEachRow("PRAGMA table_info(" + table + ")",
                         [&](sqlite3_stmt* s) { present.insert(ColumnText(s, 1)); });
    for (const std::string& column : columns) {
      if (present.count(column) == 0) {
        throw std::runtime_error(
            path + " has a schema of another COLMAP version (table '" + table +
            "' has no column '" + column + "'); this build reads COLMAP 3.8 "
            "databases: run the COLMAP that wrote it, or extract the features "
            "again with this build's `colmap feature_extractor`");
      }
    }
  }
  int user_version = 0;
  (void)db->ForEachRow("PRAGMA user_version", [&](sqlite3_stmt* s) {
    user_version = sqlite3_column_int(s, 0);
  });
  if (user_version > colmap::COLMAP_VERSION_NUMBER) {
    throw std::runtime_error(
        path + " was written by a newer COLMAP (user_version " +
        std::to_string(user_version) + ", this build is " +
        std::to_string(colmap::COLMAP_VERSION_NUMBER) +
        "); opening it would downgrade it: use that COLMAP's matchers, or "
        "extract the features again with this build");
  }
}

// Before any connection opens the file (SQLite would open a write-protected
// file read-only without a word, and leave -wal / -shm files behind it):
// the file and its folder, where SQLite creates -wal and -shm, writable.
void CheckWritePermissions(const std::string& path) {
  namespace fs = std::filesystem;
  if (::access(path.c_str(), W_OK) != 0) {
    throw std::runtime_error(
        "database " + path + " is read-only (" + std::strerror(errno) +
        "); matching writes its matches into it: make it writable (chmod u+w " +
        path + ") or work on a writable copy");
  }
  const fs::path folder = fs::absolute(path).parent_path();
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    throw std::runtime_error(
        "the folder " + folder.string() + " of database " + path +
        " is read-only (" + std::strerror(errno) + "); SQLite creates " +
        path + "-wal and " + path + "-shm beside the database while writing: "
        "make the folder writable or copy the database to a writable folder");
  }
}

// A write transaction begun and rolled back: no byte of the file changes.
void CheckWritable(const std::string& path, SqliteConnection* db,
                   const double timeout) {
  const int rc = db->Execute("BEGIN IMMEDIATE");
  if (rc == SQLITE_OK) {
    (void)db->Execute("ROLLBACK");
    return;
  }
  if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) {
    throw std::runtime_error(LockedMessage(path, timeout));
  }
  throw std::runtime_error(
      "cannot write to database " + path + " (" + db->LastError() +
      "): the file, its folder or its file system is read-only; make it "
      "writable (SQLite also creates " + path + "-wal and " + path +
      "-shm beside it) or copy the database to a writable folder");
}

}  // namespace

void CheckColmapDatabase(const std::string& path,
                         const DatabaseCheckOptions& options) {
  CheckExists(path);
  const bool write = options.access == DatabaseAccess::kWrite;
  if (write) CheckWritePermissions(path);
  SqliteConnection db(path, write, options.lock_timeout);
  const std::set<std::string> tables = ReadTables(path, &db, options.lock_timeout);
  CheckSchema(path, tables, &db);
  if (write) CheckWritable(path, &db, options.lock_timeout);
  ContentCheckOptions content;
  content.keypoint_values = options.check_keypoint_values;
  content.match_indices = options.check_match_indices;
  CheckDatabaseContent(path, content, &db);
  UseColmapConnectionSettings(options.lock_timeout);
}

void UseColmapConnectionSettings(const double lock_timeout) {
  colmap::Database::SetConnectionSettings(static_cast<int>(lock_timeout * 1000),
                                          /*durable=*/true);
}

void CheckColmapDatabaseTimed(const std::string& path,
                              const DatabaseCheckOptions& options) {
  colmap::Timer timer;
  timer.Start();
  CheckColmapDatabase(path, options);
  std::cout << colmap::StringPrintf("Database check: %.3fs", timer.ElapsedSeconds())
            << std::endl;
}

}  // namespace colmap_ext
