#include "colmap_ext/mapping/mapping_workspace.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "parallel_sfm/synthetic_scene_test_util.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

std::string FreshPath(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  return dir.string();
}

const std::vector<std::string> kNames = {"a.jpg", "b.jpg", "c.jpg", "d.jpg"};

std::vector<parallel_sfm::Cluster> TwoClusters() {
  parallel_sfm::Cluster first, second;
  first.core_images = {0, 1};
  first.images = {0, 1, 2};
  second.core_images = {2, 3};
  second.images = {1, 2, 3};
  second.component = 1;
  return {first, second};
}

TEST(MappingWorkspace, KeepsPartitionAndClustersForTheSameInputs) {
  const std::string path = FreshPath("ws_roundtrip");
  const parallel_sfm::testing::SyntheticScene scene(2, 2, 100, 3);
  parallel_sfm::ClusterModels done;
  done.num_images = 3;
  done.seconds = 1.5;
  done.models.push_back(scene.Model({0, 1, 2}));
  {
    MappingWorkspace ws(path, "f1", kNames, false);
    EXPECT_FALSE(ws.HasEarlierRun());
    EXPECT_FALSE(fs::exists(path));  // nothing written before a Save
    ws.SavePartition(TwoClusters());
    ws.SaveCluster(1, done);
  }
  MappingWorkspace again(path, "f1", kNames, false);
  EXPECT_TRUE(again.HasEarlierRun());
  const auto clusters = again.LoadPartition();
  ASSERT_TRUE(clusters);
  ASSERT_EQ(clusters->size(), 2u);
  EXPECT_EQ((*clusters)[1].images, TwoClusters()[1].images);
  EXPECT_EQ((*clusters)[1].core_images, TwoClusters()[1].core_images);
  EXPECT_EQ((*clusters)[1].component, 1);
  EXPECT_FALSE(again.LoadCluster(0));
  const auto cluster = again.LoadCluster(1);
  ASSERT_TRUE(cluster);
  EXPECT_EQ(cluster->num_images, 3u);
  ASSERT_EQ(cluster->models.size(), 1u);
  EXPECT_EQ(cluster->models[0].NumRegImages(), 3u);
  EXPECT_EQ(cluster->models[0].NumPoints3D(), done.models[0].NumPoints3D());
}

TEST(MappingWorkspace, OtherInputsAreRefusedUnlessOverwriting) {
  const std::string path = FreshPath("ws_changed");
  MappingWorkspace(path, "f1", kNames, false).SavePartition(TwoClusters());
  EXPECT_THROW(MappingWorkspace(path, "f2", kNames, false), std::runtime_error);
  MappingWorkspace fresh(path, "f2", kNames, true);
  EXPECT_FALSE(fresh.HasEarlierRun());
  EXPECT_FALSE(fresh.LoadPartition());
}

// The message a workspace at `path` is refused with, or "" when it is used.
std::string WorkspaceRefusal(const std::string& path, const bool overwrite) {
  try {
    MappingWorkspace(path, "f1", kNames, overwrite);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(MappingWorkspace, AFolderThatIsNotOursIsNeverRemoved) {
  const std::string path = FreshPath("ws_foreign");
  fs::create_directories(path + "/photos");
  std::ofstream(path + "/notes.txt") << "mine";
  for (const bool overwrite : {false, true}) {
    const std::string message = WorkspaceRefusal(path, overwrite);
    EXPECT_NE(message.find("did not write"), std::string::npos) << message;
    EXPECT_EQ(message.find("--overwrite"), std::string::npos) << message;
  }
  EXPECT_TRUE(fs::exists(path + "/notes.txt"));
  EXPECT_TRUE(fs::exists(path + "/photos"));
}

TEST(MappingWorkspace, AFileIsRefusedAndAnEmptyFolderUsed) {
  const std::string file = FreshPath("ws_file");
  std::ofstream(file) << "mine";
  EXPECT_NE(WorkspaceRefusal(file, true).find("is a file"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(file));
  const std::string empty = FreshPath("ws_empty");
  fs::create_directories(empty);
  EXPECT_EQ(WorkspaceRefusal(empty, false), "");
}

TEST(MappingWorkspace, OurNamesWithoutAManifestAreRefused) {
  const std::string path = FreshPath("ws_no_manifest");
  fs::create_directories(path + "/cluster_0");
  EXPECT_NE(WorkspaceRefusal(path, true).find("no parallel_mapper workspace manifest"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(path + "/cluster_0"));
}

TEST(MappingWorkspace, OverwriteKeepsAForeignFileInOurWorkspace) {
  const std::string path = FreshPath("ws_ours_plus");
  MappingWorkspace(path, "f1", kNames, false).SavePartition(TwoClusters());
  std::ofstream(path + "/notes.txt") << "mine";
  EXPECT_NE(WorkspaceRefusal(path, true).find("notes.txt"), std::string::npos);
  EXPECT_TRUE(fs::exists(path + "/notes.txt"));
  EXPECT_TRUE(fs::exists(path + "/partition.txt"));
  fs::remove(path + "/notes.txt");
  EXPECT_EQ(WorkspaceRefusal(path, true), "");
  EXPECT_FALSE(fs::exists(path));
}

TEST(MappingFingerprint, ChangesWithEdgesAndOptions) {
  parallel_sfm::ViewGraphOptions options;
  const parallel_sfm::ViewGraph graph(options, 3, {{0, 1, 100, 0.5}, {1, 2, 80, 0.4}});
  const parallel_sfm::ViewGraph other(options, 3, {{0, 1, 100, 0.5}, {1, 2, 81, 0.4}});
  const std::vector<std::string> names(kNames.begin(), kNames.begin() + 3);
  EXPECT_EQ(MappingFingerprint(names, graph, "x=1\n"),
            MappingFingerprint(names, graph, "x=1\n"));
  EXPECT_NE(MappingFingerprint(names, graph, "x=1\n"),
            MappingFingerprint(names, other, "x=1\n"));
  EXPECT_NE(MappingFingerprint(names, graph, "x=1\n"),
            MappingFingerprint(names, graph, "x=2\n"));
}

}  // namespace
}  // namespace colmap_ext
