#include "colmap_ext/mpi/scratch_matcher.h"

#include <algorithm>
#include <filesystem>
#include <iterator>
#include <set>
#include <stdexcept>

#include "colmap_ext/matching/block_matcher.h"
#include "colmap_ext/mpi/scratch_rows.h"
#include "colmap_ext/mpi/wire_format.h"
#include "util/timer.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

// A job's pretest as one byte: 0 none, else 1 + BlockPretester::Untested.
uint8_t EncodePretest(const std::optional<BlockPretester::Untested>& pretest) {
  return pretest ? static_cast<uint8_t>(1 + static_cast<int>(*pretest)) : 0;
}

std::optional<BlockPretester::Untested> DecodePretest(const uint8_t code) {
  switch (code) {
    case 0:
      return std::nullopt;
    case 1 + static_cast<int>(BlockPretester::Untested::kNone):
      return BlockPretester::Untested::kNone;
    case 1 + static_cast<int>(BlockPretester::Untested::kWholeImages):
      return BlockPretester::Untested::kWholeImages;
    default:
      throw std::runtime_error("a malformed matching job");
  }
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

std::string MatchingJobMaker::Make(
    const retrieval::ImageIdPairs& pairs, std::set<colmap::image_t>* held,
    const std::optional<BlockPretester::Untested> pretest) {
  ByteWriter writer;
  writer.Put<uint8_t>(EncodePretest(pretest));
  writer.Put<uint32_t>(static_cast<uint32_t>(pairs.size()));
  for (const auto& [a, b] : pairs) {
    writer.Put<uint32_t>(a);
    writer.Put<uint32_t>(b);
  }
  const std::set<colmap::image_t> needed = ImagesOf(pairs);
  std::set<colmap::image_t> missing;
  std::set_difference(needed.begin(), needed.end(), held->begin(), held->end(),
                      std::inserter(missing, missing.end()));
  AppendImageRows(&survey_, database_path_, missing, &writer);
  *held = needed;
  return std::move(writer).Bytes();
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
  scratch_path_ = NewScratchPath();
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
  const std::optional<BlockPretester::Untested> pretest =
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
      pretester_ = std::make_unique<BlockPretester>(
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
