#include "colmap_ext/database/sqlite_connection.h"

#include <stdexcept>

namespace colmap_ext {

SqliteConnection::SqliteConnection(const std::string& path, const bool writable,
                                   const double busy_timeout_seconds) {
  const int flags = writable ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY;
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string reason = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw std::runtime_error("cannot open " + path + ": " + reason);
  }
  sqlite3_busy_timeout(db_, static_cast<int>(busy_timeout_seconds * 1000));
}

SqliteConnection::~SqliteConnection() { sqlite3_close_v2(db_); }

int SqliteConnection::ForEachRow(
    const std::string& sql, const std::function<void(sqlite3_stmt*)>& row) {
  sqlite3_stmt* stmt = nullptr;
  int rc = sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt);
    return rc;
  }
  try {
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
      if (row) row(stmt);
    }
  } catch (...) {
    sqlite3_finalize(stmt);
    throw;
  }
  sqlite3_finalize(stmt);
  return rc;
}

int SqliteConnection::Execute(const std::string& sql) {
  return sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr);
}

std::string SqliteConnection::LastError() const { return sqlite3_errmsg(db_); }

std::string ColumnText(sqlite3_stmt* stmt, const int column) {
  const unsigned char* text = sqlite3_column_text(stmt, column);
  return text ? reinterpret_cast<const char*>(text) : "";
}

}  // namespace colmap_ext
