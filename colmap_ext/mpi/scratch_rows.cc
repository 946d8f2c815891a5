#include "colmap_ext/mpi/scratch_rows.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

// Scratch files of ranks that were killed (kill -9 leaves them behind).
void RemoveScratchOfDeadProcesses() {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(fs::temp_directory_path(), error)) {
    const std::string name = entry.path().filename().string();
    int pid = 0;
    if (std::sscanf(name.c_str(), "colmap_ext-scratch-%d-", &pid) != 1) continue;
    if (pid > 0 && kill(pid, 0) != 0 && errno == ESRCH) {
      fs::remove(entry.path(), error);
    }
  }
}

std::string ScratchPath() {
  static std::atomic<int> counter{0};
  return (fs::temp_directory_path() /
          ("colmap_ext-scratch-" + std::to_string(getpid()) + "-" +
           std::to_string(counter++) + ".db"))
      .string();
}

// The tables a block's images need, with the columns copied (COLMAP 3.8).
struct TableColumns {
  const char* table;
  const char* columns;
  int num_columns;
  bool by_camera;  // rows of the images' cameras, not of the images
};
constexpr TableColumns kTables[] = {
    {"cameras", "camera_id, model, width, height, params, prior_focal_length", 6,
     true},
    {"images",
     "image_id, name, camera_id, prior_qw, prior_qx, prior_qy, prior_qz, "
     "prior_tx, prior_ty, prior_tz",
     10, false},
    {"keypoints", "image_id, rows, cols, data", 4, false},
    {"descriptors", "image_id, rows, cols, data", 4, false},
};

void BindValue(ByteReader* reader, sqlite3_stmt* stmt, const int column) {
  const auto type = reader->Get<uint8_t>();
  switch (type) {
    case SQLITE_INTEGER:
      sqlite3_bind_int64(stmt, column, reader->Get<int64_t>());
      break;
    case SQLITE_FLOAT:
      sqlite3_bind_double(stmt, column, reader->Get<double>());
      break;
    case SQLITE_TEXT:
    case SQLITE_BLOB: {
      const std::string bytes = reader->GetString();
      if (type == SQLITE_TEXT) {
        sqlite3_bind_text(stmt, column, bytes.data(),
                          static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
      } else {
        sqlite3_bind_blob(stmt, column, bytes.data(),
                          static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
      }
      break;
    }
    default:
      sqlite3_bind_null(stmt, column);
  }
}

void PutValue(sqlite3_stmt* stmt, const int column, ByteWriter* writer) {
  const int type = sqlite3_column_type(stmt, column);
  writer->Put<uint8_t>(static_cast<uint8_t>(type));
  switch (type) {
    case SQLITE_INTEGER:
      writer->Put<int64_t>(sqlite3_column_int64(stmt, column));
      break;
    case SQLITE_FLOAT:
      writer->Put<double>(sqlite3_column_double(stmt, column));
      break;
    case SQLITE_TEXT:
    case SQLITE_BLOB: {
      const void* data = type == SQLITE_TEXT
                             ? static_cast<const void*>(sqlite3_column_text(stmt, column))
                             : sqlite3_column_blob(stmt, column);
      writer->PutString(std::string(static_cast<const char*>(data),
                                    sqlite3_column_bytes(stmt, column)));
      break;
    }
    default:
      break;
  }
}

}  // namespace

void LoadImages(const retrieval::ImageIdPairs& pairs, ByteReader* rows,
                const std::string& scratch_path, SqliteConnection* sql) {
  const std::string keep = ImageIdList(ImagesOf(pairs));
  auto fail = [&](const std::string& what) {
    const std::string reason = sql->LastError();
    (void)sql->Execute("ROLLBACK");
    return std::runtime_error("scratch database " + scratch_path + ": " +
                              what + ": " + reason);
  };
  if (sql->Execute("BEGIN; DELETE FROM matches; DELETE FROM "
                    "two_view_geometries; DELETE FROM keypoints WHERE image_id "
                    "NOT IN " + keep + "; DELETE FROM descriptors WHERE "
                    "image_id NOT IN " + keep + "; DELETE FROM images WHERE "
                    "image_id NOT IN " + keep) != SQLITE_OK) {
    throw fail("cannot clear the last block");
  }
  for (const TableColumns& t : kTables) {
    std::string marks = "?";
    for (int c = 1; c < t.num_columns; ++c) marks += ",?";
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(sql->Handle(),
                           ("INSERT OR REPLACE INTO " + std::string(t.table) +
                            " (" + t.columns + ") VALUES (" + marks + ")")
                               .c_str(),
                           -1, &stmt, nullptr) != SQLITE_OK) {
      sqlite3_finalize(stmt);
      throw fail(std::string("cannot prepare the copy of ") + t.table);
    }
    const uint32_t num_rows = rows->Get<uint32_t>();
    for (uint32_t r = 0; r < num_rows; ++r) {
      for (int c = 0; c < t.num_columns; ++c) BindValue(rows, stmt, c + 1);
      if (sqlite3_step(stmt) != SQLITE_DONE) {
        sqlite3_finalize(stmt);
        throw fail(std::string("cannot copy a row of ") + t.table);
      }
      sqlite3_reset(stmt);
    }
    sqlite3_finalize(stmt);
  }
  if (!rows->AtEnd()) throw std::runtime_error("a malformed matching job");
  if (sql->Execute("COMMIT") != SQLITE_OK) throw fail("cannot commit the copy");
}


std::string ImageIdList(const std::set<colmap::image_t>& ids) {
  std::string list;
  for (const colmap::image_t id : ids) {
    list += (list.empty() ? "" : ",") + std::to_string(id);
  }
  return "(" + list + ")";
}

std::set<colmap::image_t> ImagesOf(const retrieval::ImageIdPairs& pairs) {
  std::set<colmap::image_t> ids;
  for (const auto& [a, b] : pairs) {
    ids.insert(a);
    ids.insert(b);
  }
  return ids;
}


void AppendImageRows(SqliteConnection* survey, const std::string& database_path,
                     const std::set<colmap::image_t>& images, ByteWriter* writer) {
  const std::string ids = ImageIdList(images);
  for (const TableColumns& t : kTables) {
    const std::string where =
        t.by_camera
            ? "camera_id IN (SELECT camera_id FROM images WHERE image_id IN " +
                  ids + ")"
            : "image_id IN " + ids;
    ByteWriter rows;
    uint32_t num_rows = 0;
    const int rc = survey->ForEachRow(
        "SELECT " + std::string(t.columns) + " FROM " + t.table + " WHERE " + where,
        [&](sqlite3_stmt* stmt) {
          for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
            PutValue(stmt, c, &rows);
          }
          ++num_rows;
        });
    if (rc != SQLITE_DONE) {
      throw std::runtime_error(std::string("cannot read the ") + t.table +
                               " of a block from " + database_path + ": " +
                               survey->LastError());
    }
    writer->Put<uint32_t>(num_rows);
    writer->PutBytes(std::move(rows).Bytes());
  }
}

std::string NewScratchPath() {
  RemoveScratchOfDeadProcesses();
  return ScratchPath();
}

}  // namespace colmap_ext
