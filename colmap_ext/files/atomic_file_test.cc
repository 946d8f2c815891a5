#include "colmap_ext/files/atomic_file.h"

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

fs::path FreshFolder(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(WriteFileAtomically, WritesAndReplaces) {
  const fs::path path = FreshFolder("atomic_write") / "list.txt";
  WriteFileAtomically(path.string(), [](std::ostream& f) { f << "first\n"; });
  EXPECT_EQ(ReadAll(path), "first\n");
  WriteFileAtomically(path.string(), [](std::ostream& f) { f << "second\n"; });
  EXPECT_EQ(ReadAll(path), "second\n");
  EXPECT_FALSE(fs::exists(TemporarySibling(path.string())));
}

TEST(WriteFileAtomically, FailedWriterLeavesTheOldFile) {
  const fs::path path = FreshFolder("atomic_fail") / "list.txt";
  WriteFileAtomically(path.string(), [](std::ostream& f) { f << "kept\n"; });
  EXPECT_THROW(WriteFileAtomically(path.string(),
                                   [](std::ostream& f) {
                                     f << "half";
                                     throw std::runtime_error("writer failed");
                                   }),
               std::runtime_error);
  EXPECT_EQ(ReadAll(path), "kept\n");
  EXPECT_FALSE(fs::exists(TemporarySibling(path.string())));
}

TEST(WriteFileAtomically, StreamErrorIsReportedAndLeavesTheOldFile) {
  const fs::path path = FreshFolder("atomic_badbit") / "list.txt";
  WriteFileAtomically(path.string(), [](std::ostream& f) { f << "kept\n"; });
  try {
    // What a full disk does to the stream.
    WriteFileAtomically(path.string(), [](std::ostream& f) {
      f << "half";
      f.setstate(std::ios::badbit);
    });
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(ReadAll(path), "kept\n");
  EXPECT_FALSE(fs::exists(TemporarySibling(path.string())));
}

TEST(WriteFileAtomically, MissingFolderNamesThePath) {
  const fs::path path = FreshFolder("atomic_missing") / "no" / "list.txt";
  try {
    WriteFileAtomically(path.string(), [](std::ostream& f) { f << "x"; });
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("list.txt"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(RemoveTemporarySiblings, RemovesOnlyHalfWrittenEntries) {
  const fs::path dir = FreshFolder("atomic_leftovers");
  for (const char* name : {"summary.json", "summary.json.tmp-12", "a.tmp-",
                           "a.tmp-12x", ".tmp-5", "cluster_3"}) {
    std::ofstream(dir / name) << "x";
  }
  fs::create_directories(dir / "cluster_2.tmp-4711" / "0");
  std::ofstream(dir / "cluster_2.tmp-4711" / "0" / "cameras.bin") << "x";
  EXPECT_EQ(RemoveTemporarySiblings(dir.string()), 2u);
  std::set<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir)) {
    left.insert(entry.path().filename().string());
  }
  EXPECT_EQ(left, (std::set<std::string>{"summary.json", "a.tmp-", "a.tmp-12x",
                                         ".tmp-5", "cluster_3"}));
  EXPECT_EQ(RemoveTemporarySiblings(dir.string()), 0u);
  EXPECT_EQ(RemoveTemporarySiblings((dir / "missing").string()), 0u);
}

TEST(RemoveTemporarySiblings, OnlyOfTheNamesItIsToldAreOwn) {
  const fs::path dir = FreshFolder("atomic_own_leftovers");
  for (const char* name : {"summary.json.tmp-12", "notes.txt.tmp-12"}) {
    std::ofstream(dir / name) << "x";
  }
  EXPECT_EQ(RemoveTemporarySiblings(
                dir.string(),
                [](const std::string& name) { return name == "summary.json"; }),
            1u);
  EXPECT_TRUE(fs::exists(dir / "notes.txt.tmp-12"));
}

}  // namespace
}  // namespace colmap_ext
