#include "colmap_ext/mapping/model_output.h"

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

TEST(IsModelFolder, OnlyAModelsFiles) {
  const fs::path out = FreshFolder("models_only");
  WriteMarker(out / "0", "model");
  EXPECT_TRUE(IsModelFolder((out / "0").string()));
  std::ofstream(out / "0" / "project.ini") << "[x]\n";
  EXPECT_TRUE(IsModelFolder((out / "0").string()));
  std::ofstream(out / "0" / "notes.txt") << "mine";
  EXPECT_FALSE(IsModelFolder((out / "0").string()));
  WriteMarker(out / "model", "named");
  EXPECT_FALSE(IsModelFolder((out / "model").string()));
}

TEST(HoldsEarlierOutput, ModelsAndOwnFilesButNoForeignOnes) {
  const fs::path out = FreshFolder("models_earlier");
  EXPECT_FALSE(HoldsEarlierOutput(out.string(), ""));
  std::ofstream(out / "notes.txt") << "the user's, under no name we write";
  fs::create_directories(out / "workspace" / "x");
  EXPECT_FALSE(HoldsEarlierOutput(out.string(), (out / "workspace").string()));
  WriteMarker(out / "0", "model");
  std::ofstream(out / "summary.json") << "{\"command\":\"parallel_mapper\"}";
  EXPECT_TRUE(HoldsEarlierOutput(out.string(), (out / "workspace").string()));
  std::ofstream(out / "summary.json") << "{\"mine\": 1}";
  EXPECT_THROW(HoldsEarlierOutput(out.string(), ""), std::runtime_error);
  fs::remove(out / "summary.json");
  std::ofstream(out / "0" / "dense.txt") << "mine";
  try {
    (void)HoldsEarlierOutput(out.string(), "");
    ADD_FAILURE() << "a model folder with other files passed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a COLMAP model"), std::string::npos);
    EXPECT_EQ(std::string(e.what()).find("--overwrite"), std::string::npos);
  }
}

}  // namespace
}  // namespace colmap_ext
