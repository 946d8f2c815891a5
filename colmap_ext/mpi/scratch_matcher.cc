#include "colmap_ext/mpi/scratch_matcher.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <set>
#include <stdexcept>
#include <type_traits>

#include "colmap_ext/matching/block_matcher.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutMatches(const colmap::FeatureMatches& matches) {
    Put<uint32_t>(static_cast<uint32_t>(matches.size()));
    for (const auto& m : matches) {
      Put<uint32_t>(m.point2D_idx1);
      Put<uint32_t>(m.point2D_idx2);
    }
  }
  void PutString(const std::string& text) {
    Put<uint32_t>(static_cast<uint32_t>(text.size()));
    bytes_ += text;
  }
  template <typename Matrix>
  void PutMatrix(const Matrix& matrix) {
    for (int i = 0; i < matrix.size(); ++i) Put<double>(matrix.data()[i]);
  }
  std::string Bytes() && { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (offset_ + sizeof(T) > bytes_.size()) {
      throw std::runtime_error("a truncated message from an MPI rank");
    }
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  colmap::FeatureMatches GetMatches() {
    const uint32_t n = Get<uint32_t>();
    if (n > (bytes_.size() - offset_) / 8) {
      throw std::runtime_error("a malformed matching result from an MPI rank");
    }
    colmap::FeatureMatches matches(n);
    for (auto& m : matches) {
      m.point2D_idx1 = Get<uint32_t>();
      m.point2D_idx2 = Get<uint32_t>();
    }
    return matches;
  }
  std::string GetString() {
    const uint32_t n = Get<uint32_t>();
    if (n > bytes_.size() - offset_) {
      throw std::runtime_error("a malformed message from an MPI rank");
    }
    offset_ += n;
    return bytes_.substr(offset_ - n, n);
  }
  template <typename Matrix>
  void GetMatrix(Matrix* matrix) {
    for (int i = 0; i < matrix->size(); ++i) matrix->data()[i] = Get<double>();
  }
  bool AtEnd() const { return offset_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  size_t offset_ = 0;
};

// A job's pretest as one byte: 0 none, else 1 + PairPretester::Untested.
uint8_t EncodePretest(const std::optional<PairPretester::Untested>& pretest) {
  return pretest ? static_cast<uint8_t>(1 + static_cast<int>(*pretest)) : 0;
}

std::optional<PairPretester::Untested> DecodePretest(const uint8_t code) {
  switch (code) {
    case 0:
      return std::nullopt;
    case 1 + static_cast<int>(PairPretester::Untested::kNone):
      return PairPretester::Untested::kNone;
    case 1 + static_cast<int>(PairPretester::Untested::kWholeImages):
      return PairPretester::Untested::kWholeImages;
    default:
      throw std::runtime_error("a malformed matching job");
  }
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

// Keeps the block's images in the scratch database, drops the others and
// inserts the job's rows (what MatchingJobMaker::Make put after the pairs).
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

}  // namespace

std::string EncodeMatchedBlock(const MatchedBlock& block) {
  ByteWriter writer;
  writer.Put<double>(block.seconds);
  writer.Put<uint32_t>(block.num_tested);
  writer.Put<double>(block.pretest_seconds);
  writer.Put<uint32_t>(static_cast<uint32_t>(block.failed.size()));
  for (const auto& [a, b] : block.failed) {
    writer.Put<uint32_t>(a);
    writer.Put<uint32_t>(b);
  }
  writer.Put<uint32_t>(static_cast<uint32_t>(block.pairs.size()));
  for (const MatchedPair& pair : block.pairs) {
    writer.Put<uint32_t>(pair.image_id1);
    writer.Put<uint32_t>(pair.image_id2);
    writer.PutMatches(pair.matches);
    const colmap::TwoViewGeometry& g = pair.geometry;
    writer.Put<int32_t>(g.config);
    writer.PutMatrix(g.F);
    writer.PutMatrix(g.E);
    writer.PutMatrix(g.H);
    writer.PutMatrix(g.qvec);
    writer.PutMatrix(g.tvec);
    writer.PutMatches(g.inlier_matches);
  }
  return std::move(writer).Bytes();
}

MatchedBlock DecodeMatchedBlock(const std::string& bytes) {
  ByteReader reader(bytes);
  MatchedBlock block;
  block.seconds = reader.Get<double>();
  block.num_tested = reader.Get<uint32_t>();
  block.pretest_seconds = reader.Get<double>();
  const uint32_t num_failed = reader.Get<uint32_t>();
  if (num_failed > bytes.size() / 8) {
    throw std::runtime_error("a malformed matching result from an MPI rank");
  }
  block.failed.resize(num_failed);
  for (auto& [a, b] : block.failed) {
    a = reader.Get<uint32_t>();
    b = reader.Get<uint32_t>();
  }
  const uint32_t num_pairs = reader.Get<uint32_t>();
  if (num_pairs > bytes.size() / 8) {
    throw std::runtime_error("a malformed matching result from an MPI rank");
  }
  block.pairs.resize(num_pairs);
  for (MatchedPair& pair : block.pairs) {
    pair.image_id1 = reader.Get<uint32_t>();
    pair.image_id2 = reader.Get<uint32_t>();
    pair.matches = reader.GetMatches();
    colmap::TwoViewGeometry& g = pair.geometry;
    g.config = reader.Get<int32_t>();
    reader.GetMatrix(&g.F);
    reader.GetMatrix(&g.E);
    reader.GetMatrix(&g.H);
    reader.GetMatrix(&g.qvec);
    reader.GetMatrix(&g.tvec);
    g.inlier_matches = reader.GetMatches();
  }
  if (!reader.AtEnd()) {
    throw std::runtime_error("a malformed matching result from an MPI rank");
  }
  return block;
}

MatchingJobMaker::MatchingJobMaker(const std::string& database_path,
                                   const double lock_timeout)
    : database_path_(database_path),
      survey_(database_path, /*writable=*/false, lock_timeout) {}

void MatchingJobMaker::AppendRows(const std::string& table,
                                  const std::string& columns,
                                  const std::string& where, std::string* bytes) {
  ByteWriter rows;
  uint32_t num_rows = 0;
  const int rc = survey_.ForEachRow(
      "SELECT " + columns + " FROM " + table + " WHERE " + where,
      [&](sqlite3_stmt* stmt) {
        for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
          PutValue(stmt, c, &rows);
        }
        ++num_rows;
      });
  if (rc != SQLITE_DONE) {
    throw std::runtime_error("cannot read the " + table + " of a block from " +
                             database_path_ + ": " + survey_.LastError());
  }
  ByteWriter header;
  header.Put<uint32_t>(num_rows);
  *bytes += std::move(header).Bytes() + std::move(rows).Bytes();
}

std::string MatchingJobMaker::Make(
    const retrieval::ImageIdPairs& pairs, std::set<colmap::image_t>* held,
    const std::optional<PairPretester::Untested> pretest) {
  ByteWriter writer;
  writer.Put<uint8_t>(EncodePretest(pretest));
  writer.Put<uint32_t>(static_cast<uint32_t>(pairs.size()));
  for (const auto& [a, b] : pairs) {
    writer.Put<uint32_t>(a);
    writer.Put<uint32_t>(b);
  }
  std::string bytes = std::move(writer).Bytes();
  const std::set<colmap::image_t> needed = ImagesOf(pairs);
  std::set<colmap::image_t> missing;
  std::set_difference(needed.begin(), needed.end(), held->begin(), held->end(),
                      std::inserter(missing, missing.end()));
  const std::string ids = ImageIdList(missing);
  for (const TableColumns& t : kTables) {
    const std::string where =
        t.by_camera
            ? "camera_id IN (SELECT camera_id FROM images WHERE image_id IN " +
                  ids + ")"
            : "image_id IN " + ids;
    AppendRows(t.table, t.columns, where, &bytes);
  }
  *held = needed;
  return bytes;
}

ScratchMatcher::ScratchMatcher(const colmap::SiftMatchingOptions& options,
                               const BlockMatcherOptions& matcher)
    : options_(options), matcher_(matcher) {}

ScratchMatcher::~ScratchMatcher() {
  sql_.reset();
  scratch_.reset();
  if (!scratch_path_.empty()) {
    std::error_code error;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      fs::remove(scratch_path_ + suffix, error);
    }
  }
}

void ScratchMatcher::Open() {
  RemoveScratchOfDeadProcesses();
  scratch_path_ = ScratchPath();
  // COLMAP's Database creates its schema in the new file.
  scratch_ = std::make_unique<colmap::Database>(scratch_path_);
  sql_ = std::make_unique<SqliteConnection>(scratch_path_, /*writable=*/true,
                                            /*busy_timeout_seconds=*/10);
  // A scratch file that ends with the process need not survive a power cut.
  (void)sql_->Execute("PRAGMA synchronous=OFF");
}

MatchedBlock ScratchMatcher::Match(const std::string& job) {
  colmap::Timer timer;
  timer.Start();
  if (!sql_) Open();
  ByteReader reader(job);
  const std::optional<PairPretester::Untested> pretest =
      DecodePretest(reader.Get<uint8_t>());
  retrieval::ImageIdPairs pairs(reader.Get<uint32_t>());
  for (auto& [a, b] : pairs) {
    a = reader.Get<uint32_t>();
    b = reader.Get<uint32_t>();
  }
  LoadImages(pairs, &reader, scratch_path_, sql_.get());
  MatchedBlock block;
  if (pretest) {
    if (!pretester_) {
      pretester_ = std::make_unique<PairPretester>(
          options_, matcher_.pretest, matcher_.feature_cache_size, scratch_.get(),
          /*stop=*/nullptr);
    }
    PretestFigures figures;
    pairs = pretester_->Filter(pairs, &figures, *pretest, &block.failed);
    block.num_tested = static_cast<uint32_t>(figures.num_tested);
    block.pretest_seconds = figures.seconds;
  }
  // A new matcher per block: its cache knows the images present at setup.
  if (!pairs.empty()) {
    MakeBlockMatcher(options_, matcher_, scratch_.get())->MatchInOneTransaction(pairs);
  }
  // Pair by pair, as COLMAP wrote them (ReadAllMatches skips empty rows).
  for (const auto& [a, b] : pairs) {
    if (!scratch_->ExistsMatches(a, b) || !scratch_->ExistsInlierMatches(a, b)) {
      throw std::runtime_error("COLMAP's matcher left pair " + std::to_string(a) +
                               "-" + std::to_string(b) + " of a block unmatched");
    }
    MatchedPair pair;
    pair.image_id1 = a;
    pair.image_id2 = b;
    pair.matches = scratch_->ReadMatches(a, b);
    pair.geometry = scratch_->ReadTwoViewGeometry(a, b);
    block.pairs.push_back(std::move(pair));
  }
  block.seconds = timer.ElapsedSeconds();
  return block;
}

MpiJobFunction ScratchMatchingJob(std::shared_ptr<ScratchMatcher> matcher) {
  return [matcher](const std::string& job) {
    return EncodeMatchedBlock(matcher->Match(job));
  };
}

}  // namespace colmap_ext
