#include "colmap_ext/mapping/mapping_workspace.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "colmap_ext/files/atomic_file.h"
#include "colmap_ext/mapping/model_output.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

constexpr char kFormat[] = "colmap_ext parallel_mapper workspace 1";

// FNV-1a, 64 bit: stable across runs and builds (std::hash is not).
class Fnv1a {
 public:
  void Add(const std::string& text) {
    for (const unsigned char c : text) hash_ = (hash_ ^ c) * 1099511628211ULL;
    hash_ = (hash_ ^ 0xff) * 1099511628211ULL;  // field separator
  }
  std::string Hex() const {
    std::ostringstream out;
    out << std::hex << std::setw(16) << std::setfill('0') << hash_;
    return out.str();
  }

 private:
  uint64_t hash_ = 14695981039346656037ULL;
};

std::string ReadFormat(const fs::path& manifest) {
  std::ifstream file(manifest);
  std::string format;
  std::getline(file, format);
  return format;
}

std::string ReadFingerprint(const fs::path& manifest) {
  std::ifstream file(manifest);
  std::string format, key, value;
  std::getline(file, format);
  file >> key >> value;
  if (format != kFormat || key != "fingerprint") return "";
  return value;
}

// The names a workspace writes beside its manifest.
bool IsWorkspaceEntry(const fs::path& entry) {
  static const std::regex own("manifest\\.txt|partition\\.txt|cluster_[0-9]+");
  return std::regex_match(WithoutTemporarySuffix(entry.filename().string()), own);
}

std::string ClusterFolder(const std::string& path, const int index) {
  return (fs::path(path) / ("cluster_" + std::to_string(index))).string();
}

}  // namespace

std::string MappingFingerprint(const std::vector<std::string>& image_names,
                               const parallel_sfm::ViewGraph& graph,
                               const std::string& options_text) {
  Fnv1a hash;
  for (const std::string& name : image_names) hash.Add(name);
  std::vector<std::string> edges;
  for (const auto& e : graph.Edges()) {
    const auto& [a, b] = std::minmax(image_names[e.image1], image_names[e.image2]);
    edges.push_back(a + "\n" + b + "\n" + std::to_string(e.num_inliers));
  }
  std::sort(edges.begin(), edges.end());
  for (const std::string& edge : edges) hash.Add(edge);
  hash.Add(options_text);
  return hash.Hex();
}

void CheckWorkspaceFolder(const std::string& path) {
  if (!fs::exists(fs::symlink_status(path))) return;
  const std::string what = "--ParallelMapping.workspace_path " + path;
  const std::string todo =
      ": parallel_mapper keeps its finished stages in a folder of its own "
      "(by default OUTPUT/workspace). Pass a new or empty folder as "
      "--ParallelMapping.workspace_path, or move that away";
  if (!fs::is_directory(path)) throw std::runtime_error(what + " is a file" + todo);
  const fs::path manifest = fs::path(path) / "manifest.txt";
  bool empty = true;
  for (const auto& entry : fs::directory_iterator(path)) {
    empty = false;
    if (!IsWorkspaceEntry(entry.path())) {
      throw std::runtime_error(what + " holds " + entry.path().string() +
                               ", which parallel_mapper did not write" + todo);
    }
  }
  if (!empty && (!fs::is_regular_file(manifest) || ReadFormat(manifest) != kFormat)) {
    throw std::runtime_error(what + " is not empty and has no parallel_mapper "
                             "workspace manifest" + todo);
  }
}

MappingWorkspace::MappingWorkspace(std::string path, std::string fingerprint,
                                   std::vector<std::string> image_names,
                                   const bool overwrite)
    : path_(std::move(path)),
      fingerprint_(std::move(fingerprint)),
      image_names_(std::move(image_names)) {
  for (size_t v = 0; v < image_names_.size(); ++v) {
    vertex_of_[image_names_[v]] = static_cast<int>(v);
  }
  const fs::path manifest = fs::path(path_) / "manifest.txt";
  CheckWorkspaceFolder(path_);
  if (!fs::exists(path_) || fs::is_empty(path_)) return;
  if (overwrite) {  // a workspace of ours and nothing else (checked above)
    fs::remove_all(path_);
    return;
  }
  if (!fs::exists(manifest) || ReadFingerprint(manifest) != fingerprint_) {
    throw std::runtime_error(
        "the workspace " + path_ + " holds a run of other inputs (the images, "
        "their verified pairs or the options changed since); pass "
        "--overwrite 1 to map afresh, or another "
        "--ParallelMapping.workspace_path");
  }
  has_earlier_run_ = true;
  holds_these_inputs_ = true;
}

void MappingWorkspace::CreateWithManifest() {
  fs::create_directories(path_);
  WriteFileAtomically((fs::path(path_) / "manifest.txt").string(),
                      [&](std::ostream& f) {
                        f << kFormat << "\nfingerprint " << fingerprint_ << "\n";
                      });
  holds_these_inputs_ = true;
}

std::optional<std::vector<parallel_sfm::Cluster>> MappingWorkspace::LoadPartition() {
  std::ifstream file(fs::path(path_) / "partition.txt");
  if (!holds_these_inputs_ || !file) return std::nullopt;
  std::vector<parallel_sfm::Cluster> clusters;
  std::string word, name;
  int index, component, num_core, num_images;
  while (file >> word >> index >> component >> num_core >> num_images) {
    std::getline(file, name);  // rest of the header line
    parallel_sfm::Cluster cluster;
    cluster.component = component;
    for (int i = 0; i < num_images && std::getline(file, name); ++i) {
      const int v = vertex_of_.at(name);  // the fingerprint covers the names
      cluster.images.push_back(v);
      if (i < num_core) cluster.core_images.push_back(v);
    }
    std::sort(cluster.images.begin(), cluster.images.end());
    clusters.push_back(std::move(cluster));
  }
  return clusters;
}

void MappingWorkspace::SavePartition(
    const std::vector<parallel_sfm::Cluster>& clusters) {
  CreateWithManifest();
  WriteFileAtomically((fs::path(path_) / "partition.txt").string(),
                      [&](std::ostream& f) {
    for (size_t k = 0; k < clusters.size(); ++k) {
      const auto& c = clusters[k];
      f << "cluster " << k << " " << c.component << " " << c.core_images.size()
        << " " << c.images.size() << "\n";
      for (const int v : c.core_images) f << image_names_[v] << "\n";
      for (const int v : c.images) {
        if (!std::binary_search(c.core_images.begin(), c.core_images.end(), v)) {
          f << image_names_[v] << "\n";
        }
      }
    }
  });
}

std::optional<parallel_sfm::ClusterModels> MappingWorkspace::LoadCluster(
    const int index) {
  const fs::path dir = ClusterFolder(path_, index);
  std::ifstream stats(dir / "stats.txt");
  if (!holds_these_inputs_ || !stats) return std::nullopt;
  parallel_sfm::ClusterModels result;
  std::string key;
  size_t num_models = 0;
  stats >> key >> result.num_images >> key >> result.seconds >> key >> num_models;
  for (size_t m = 0; m < num_models; ++m) {
    result.models.emplace_back();
    result.models.back().ReadBinary((dir / std::to_string(m)).string());
  }
  return result;
}

void MappingWorkspace::SaveCluster(const int index,
                                   const parallel_sfm::ClusterModels& result) {
  const std::string dir = ClusterFolder(path_, index);
  const std::string tmp = TemporarySibling(dir);
  try {
    fs::remove_all(tmp);
    for (size_t m = 0; m < result.models.size(); ++m) {
      WriteCheckedModel(result.models[m], tmp + "/" + std::to_string(m));
    }
    fs::create_directories(tmp);
    WriteFileAtomically(tmp + "/stats.txt", [&](std::ostream& f) {
      f << "num_images " << result.num_images << "\nseconds " << result.seconds
        << "\nnum_models " << result.models.size() << "\n";
    });
    fs::remove_all(dir);
    fs::rename(tmp, dir);
    SyncToDisk(path_);
  } catch (const std::exception& e) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    std::cerr << "WARNING: cluster " << index + 1 << " could not be kept in "
              << "the workspace (" << e.what() << "); a rerun maps it again."
              << std::endl;
  }
}

}  // namespace colmap_ext
