// A small RAII connection for the checks that run before COLMAP's Database
// opens a file (COLMAP's own class creates missing files and exits the
// process on any SQLite error).
#pragma once

#include <sqlite3.h>

#include <functional>
#include <string>

namespace colmap_ext {

class SqliteConnection {
 public:
  // Opens `path` read-only or read-write (never creating it); statements wait
  // up to `busy_timeout_seconds` for another connection's lock. Throws
  // std::runtime_error with SQLite's reason.
  SqliteConnection(const std::string& path, bool writable,
                   double busy_timeout_seconds);
  ~SqliteConnection();
  SqliteConnection(const SqliteConnection&) = delete;
  SqliteConnection& operator=(const SqliteConnection&) = delete;

  // Runs `sql`, calling `row` for each result row. Returns SQLite's final
  // result code (SQLITE_DONE on success) instead of throwing, so that callers
  // can tell a lock (SQLITE_BUSY) from a broken file.
  [[nodiscard]] int ForEachRow(const std::string& sql,
                               const std::function<void(sqlite3_stmt*)>& row);
  // Runs statements without results; returns SQLite's result code.
  [[nodiscard]] int Execute(const std::string& sql);

  // For prepared statements with bound values (sqlite3_prepare_v2).
  sqlite3* Handle() const { return db_; }

  // SQLite's message for the last failed call.
  std::string LastError() const;

 private:
  sqlite3* db_ = nullptr;
};

// A column as text ("" for NULL).
std::string ColumnText(sqlite3_stmt* stmt, int column);

}  // namespace colmap_ext
