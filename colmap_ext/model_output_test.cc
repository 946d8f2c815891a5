#include "colmap_ext/model_output.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "parallel_sfm/synthetic_scene_test_util.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;
using parallel_sfm::testing::SyntheticScene;

fs::path FreshFolder(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<colmap::Reconstruction> Models(const std::vector<std::set<int>>& parts) {
  const SyntheticScene scene(2, 3, 200, 5);
  std::vector<colmap::Reconstruction> models;
  for (const auto& part : parts) models.push_back(scene.Model(part));
  return models;
}

void WriteMarker(const fs::path& dir, const std::string& text) {
  fs::create_directories(dir);
  std::ofstream(dir / "cameras.txt") << text;
}

TEST(WriteModelsAtomically, WritesReadableModelsAndDropsSurplusOldOnes) {
  const fs::path out = FreshFolder("models_write");
  for (const char* old : {"0", "1", "2"}) WriteMarker(out / old, "old");
  const auto models = Models({{0, 1, 2, 3}, {3, 4, 5}});
  WriteModelsAtomically(out.string(), models, [](const std::string& folder) {
    std::ofstream(folder + "/project.ini") << "[x]\n";
  });
  for (size_t i = 0; i < models.size(); ++i) {
    colmap::Reconstruction read;
    read.ReadBinary((out / std::to_string(i)).string());
    EXPECT_EQ(read.NumRegImages(), models[i].NumRegImages());
    EXPECT_EQ(read.NumPoints3D(), models[i].NumPoints3D());
    EXPECT_TRUE(fs::exists(out / std::to_string(i) / "project.ini"));
    EXPECT_FALSE(fs::exists(out / std::to_string(i) / "cameras.txt"));
  }
  EXPECT_FALSE(fs::exists(out / "2"));
  EXPECT_FALSE(fs::exists(StagingFolder(out.string())));
  EXPECT_TRUE(IsModelFolder((out / "0").string()));
}

TEST(WriteModelsAtomically, FailureBeforeTheSwapLeavesTheOutputAsItWas) {
  const fs::path out = FreshFolder("models_fail");
  WriteMarker(out / "0", "old");
  const auto models = Models({{0, 1, 2}, {2, 3, 4}});
  int calls = 0;
  EXPECT_THROW(WriteModelsAtomically(out.string(), models,
                                     [&calls](const std::string&) {
                                       if (++calls == 2) {
                                         throw std::runtime_error("disk full");
                                       }
                                     }),
               std::runtime_error);
  std::ifstream marker(out / "0" / "cameras.txt");
  std::string text;
  marker >> text;
  EXPECT_EQ(text, "old");
  EXPECT_FALSE(fs::exists(out / "1"));
  EXPECT_FALSE(fs::exists(StagingFolder(out.string())));
}

}  // namespace
}  // namespace colmap_ext
