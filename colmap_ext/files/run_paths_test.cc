#include "colmap_ext/files/run_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

// A project folder: project/db.db, project/images/a.jpg.
struct Project {
  explicit Project(const std::string& name)
      : root(fs::path(::testing::TempDir()) / name) {
    fs::remove_all(root);
    fs::create_directories(root / "images");
    std::ofstream(root / "db.db") << "database";
    std::ofstream(root / "images" / "a.jpg") << "image";
  }
  std::string Path(const std::string& relative) const {
    return (root / relative).string();
  }
  RunPaths With(const std::vector<OutputPath>& outputs) const {
    return {Path("db.db"), Path("images"), outputs};
  }
  fs::path root;
};

// The message CheckRunPaths throws, or "" when it passes.
std::string Refusal(const RunPaths& paths) {
  try {
    CheckRunPaths(paths);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(RunPaths, AcceptsOrdinaryOutputs) {
  const Project p("paths_ok");
  EXPECT_EQ(Refusal(p.With({{"--a", p.Path("pairs.txt")},
                            {"--b", p.Path("sparse"), PathKind::kFolder},
                            {"--c", p.Path("sparse/new/deeper"), PathKind::kFolder},
                            {"--d", ""}})),
            "");
}

TEST(RunPaths, RefusesTheDatabaseAndItsSideFiles) {
  const Project p("paths_db");
  for (const std::string name : {"db.db", "db.db-wal", "db.db-shm", "db.db-journal",
                                 "./images/../db.db"}) {
    const std::string message = Refusal(p.With({{"--x.summary_path", p.Path(name)}}));
    EXPECT_NE(message.find("--x.summary_path"), std::string::npos) << name;
    EXPECT_NE(message.find("is the database"), std::string::npos) << message;
  }
  fs::create_hard_link(p.Path("db.db"), p.Path("link.txt"));
  EXPECT_NE(Refusal(p.With({{"--x", p.Path("link.txt")}})).find("is the database"),
            std::string::npos);
  fs::create_symlink(p.Path("db.db"), p.Path("symlink.txt"));
  EXPECT_NE(Refusal(p.With({{"--x", p.Path("symlink.txt")}})).find("is the database"),
            std::string::npos);
}

TEST(RunPaths, RefusesTheImageFolderAndWhatIsInIt) {
  const Project p("paths_images");
  for (const std::string name : {"images", "images/a.jpg", "images/sparse"}) {
    EXPECT_NE(Refusal(p.With({{"--output_path", p.Path(name), PathKind::kFolder}}))
                  .find("inside the image folder"),
              std::string::npos)
        << name;
  }
}

TEST(RunPaths, RefusesAClearedFolderThatHoldsAnInput) {
  const Project p("paths_cleared");
  const std::string message = Refusal(
      p.With({{"--ws", p.Path(""), PathKind::kFolder, /*cleared_by_command=*/true}}));
  EXPECT_NE(message.find("holds the database"), std::string::npos) << message;
  // The same folder is fine for a report, which only adds its own files.
  EXPECT_EQ(Refusal(p.With({{"--report", p.Path(""), PathKind::kFolder}})), "");
}

TEST(RunPaths, RefusesTheWrongKindAndMissingFolders) {
  const Project p("paths_kind");
  EXPECT_NE(Refusal(p.With({{"--f", p.Path("images/..")}})).find("is a folder"),
            std::string::npos);
  std::ofstream(p.Path("file.txt")) << "x";
  EXPECT_NE(Refusal(p.With({{"--d", p.Path("file.txt"), PathKind::kFolder}}))
                .find("is a file, not a folder"),
            std::string::npos);
  EXPECT_NE(Refusal(p.With({{"--d", p.Path("file.txt/sub"), PathKind::kFolder}}))
                .find("is a file, not a folder"),
            std::string::npos);
  EXPECT_NE(Refusal(p.With({{"--f", p.Path("missing/pairs.txt")}}))
                .find("does not exist"),
            std::string::npos);
}

TEST(RunPaths, RefusesTwoOutputsAtOnePath) {
  const Project p("paths_twice");
  const std::string message = Refusal(
      p.With({{"--a", p.Path("out.txt")}, {"--b", p.Path("./out.txt")}}));
  EXPECT_NE(message.find("--b"), std::string::npos);
  EXPECT_NE(message.find("is also --a"), std::string::npos) << message;
}

TEST(RunPaths, RefusesAReadOnlyFolderUnlessRoot) {
  const Project p("paths_readonly");
  fs::create_directories(p.Path("locked"));
  ::chmod(p.Path("locked").c_str(), 0555);
  const std::string message =
      Refusal(p.With({{"--f", p.Path("locked/pairs.txt")}}));
  if (::geteuid() == 0) {
    EXPECT_EQ(message, "");  // root writes anyway (tests/user_habits.sh runs as a user)
  } else {
    EXPECT_NE(message.find("cannot be written"), std::string::npos) << message;
  }
  ::chmod(p.Path("locked").c_str(), 0755);
}

TEST(RunPaths, ComparesPathsAfterResolvingThem) {
  const Project p("paths_compare");
  EXPECT_TRUE(IsSameOrInside(p.Path("images/x/y"), p.Path("images")));
  EXPECT_TRUE(IsSameOrInside(p.Path("images"), p.Path("images/")));
  EXPECT_FALSE(IsSameOrInside(p.Path("images2"), p.Path("images")));
  EXPECT_FALSE(IsSameOrInside(p.Path("images/../db.db"), p.Path("images")));
  EXPECT_TRUE(IsSamePath(p.Path("new.txt"), p.Path("images/../new.txt")));
}

TEST(RunPaths, FindsArgumentsInBothForms) {
  const char* args[] = {"colmap", "--database_path", "a.db", "--x=1"};
  char** argv = const_cast<char**>(args);
  EXPECT_EQ(ArgumentValue(4, argv, "database_path"), "a.db");
  EXPECT_EQ(ArgumentValue(4, argv, "x"), "1");
  EXPECT_EQ(ArgumentValue(4, argv, "y"), "");
}

TEST(RunPaths, RefusesADatabaseArgumentThatIsAFolder) {
  const Project p("paths_dbarg");
  const std::string folder = p.Path("images");
  const char* args[] = {"colmap", "--database_path", folder.c_str()};
  EXPECT_FALSE(CheckDatabaseArgument(3, const_cast<char**>(args)));
  const std::string file = p.Path("db.db");
  const char* ok[] = {"colmap", "--database_path", file.c_str()};
  EXPECT_TRUE(CheckDatabaseArgument(3, const_cast<char**>(ok)));
}

}  // namespace
}  // namespace colmap_ext
