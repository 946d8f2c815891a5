#include "colmap_ext/mapping/model_output.h"

#include <fcntl.h>
#include <stdio.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>

#include "colmap_ext/files/atomic_file.h"

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

struct ExpectedFile {
  std::string name;
  uintmax_t bytes = 0;
};

// The sizes of COLMAP 3.8's binary model files (Reconstruction::WriteBinary:
// little-endian counts and records, reg. images only).
std::vector<ExpectedFile> BinaryModelFiles(const colmap::Reconstruction& model) {
  uintmax_t cameras = 8, images = 8, points = 8;
  for (const auto& [id, camera] : model.Cameras()) {
    cameras += 4 + 4 + 8 + 8 + 8 * camera.NumParams();
  }
  for (const colmap::image_t id : model.RegImageIds()) {
    const colmap::Image& image = model.Image(id);
    images += 4 + 32 + 24 + 4 + image.Name().size() + 1 + 8 +
              24 * image.NumPoints2D();
  }
  for (const auto& [id, point] : model.Points3D()) {
    points += 8 + 24 + 3 + 8 + 8 + 8 * point.Track().Length();
  }
  return {{"cameras.bin", cameras}, {"images.bin", images},
          {"points3D.bin", points}};
}

// COLMAP's writers CHECK-abort when a file cannot be opened: make sure it can.
void CheckCreatable(const fs::path& file) {
  std::ofstream probe(file, std::ios::binary | std::ios::trunc);
  if (!probe) {
    throw std::runtime_error("cannot create " + file.string() + ": " +
                             std::strerror(errno));
  }
}

void WriteAndSyncModel(const colmap::Reconstruction& model, const fs::path& dir,
                       const std::function<void(const std::string&)>& extra) {
  fs::create_directories(dir);
  const std::vector<ExpectedFile> files = BinaryModelFiles(model);
  for (const ExpectedFile& f : files) CheckCreatable(dir / f.name);
  model.WriteBinary(dir.string());
  for (const ExpectedFile& f : files) {
    const uintmax_t bytes = fs::file_size(dir / f.name);
    if (bytes != f.bytes) {
      throw std::runtime_error(
          "writing " + (dir / f.name).string() + " stopped after " +
          std::to_string(bytes) + " of " + std::to_string(f.bytes) +
          " bytes (disk full?); free space and run the command again");
    }
  }
  if (extra) extra(dir.string());
  for (const auto& entry : fs::directory_iterator(dir)) {
    SyncToDisk(entry.path().string());
  }
  SyncToDisk(dir.string());
}

// Puts `from` at `to` in one step, leaving what was at `to` at `from`.
void SwapIntoPlace(const fs::path& from, const fs::path& to) {
  const int flags = fs::exists(to) ? RENAME_EXCHANGE : RENAME_NOREPLACE;
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), flags) != 0) {
    throw std::runtime_error("cannot move " + from.string() + " to " +
                             to.string() + ": " + std::strerror(errno));
  }
}

}  // namespace

void WriteCheckedModel(const colmap::Reconstruction& model,
                       const std::string& folder) {
  WriteAndSyncModel(model, folder, nullptr);
}

std::string StagingFolder(const std::string& output_path) {
  return (fs::path(output_path) / ".colmap_ext-staging").string();
}

namespace {

// output_path/N: a model's folder name.
bool IsModelNumber(const std::string& name) {
  static const std::regex number("[0-9]+");
  return std::regex_match(name, number);
}

}  // namespace

bool IsModelFolder(const std::string& path) {
  const fs::path dir(path);
  if (!fs::is_directory(dir) ||
      !IsModelNumber(dir.filename().string()) ||
      !(fs::exists(dir / "cameras.bin") || fs::exists(dir / "cameras.txt"))) {
    return false;
  }
  static const std::regex model_file(
      "(cameras|images|points3D)\\.(bin|txt)|project\\.ini|georeference\\.txt");
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file() ||
        !std::regex_match(entry.path().filename().string(), model_file)) {
      return false;
    }
  }
  return true;
}

bool IsOwnFileOrMissing(const std::string& path, const std::string& command) {
  if (!fs::exists(fs::symlink_status(path))) return true;
  if (!fs::is_regular_file(fs::symlink_status(path))) return false;
  std::ifstream file(path, std::ios::binary);
  std::string head(4096, '\0');
  file.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(file.gcount()));
  return head.rfind("# written by colmap " + command + ":", 0) == 0 ||
         head.find("\"command\":\"" + command + "\"") != std::string::npos ||
         head.find("\"command\": \"" + command + "\"") != std::string::npos ||
         head.find("<title>" + command + " quality report</title>") !=
             std::string::npos;
}

bool IsOutputName(const std::string& name) {
  return name == "summary.json" || name == "report.html" || IsModelNumber(name);
}

bool HoldsEarlierOutput(const std::string& output_path, const std::string& skip) {
  if (!fs::is_directory(output_path)) return false;
  bool earlier = false;
  for (const auto& entry : fs::directory_iterator(output_path)) {
    std::error_code error;  // false when `skip` does not exist yet
    if (fs::equivalent(entry.path(), skip, error)) continue;
    const std::string name = entry.path().filename().string();
    if (!IsOutputName(name)) continue;
    const bool numbered = IsModelNumber(name);
    if (numbered ? IsModelFolder(entry.path().string())
                 : IsOwnFileOrMissing(entry.path().string(), "parallel_mapper")) {
      earlier = true;
      continue;
    }
    throw std::runtime_error(
        "output_path " + output_path + " holds " + entry.path().string() +
        (numbered ? ", which is not a COLMAP model or holds other files beside "
                    "one"
                  : ", which parallel_mapper did not write") +
        "; the run would write its own " + name + " there. Move it away or "
        "choose another --output_path");
  }
  return earlier;
}

void WriteModelsAtomically(
    const std::string& output_path,
    const std::vector<colmap::Reconstruction>& models,
    const std::function<void(const std::string& folder)>& write_extra) {
  const fs::path staging = StagingFolder(output_path);
  fs::remove_all(staging);
  try {
    for (size_t i = 0; i < models.size(); ++i) {
      WriteAndSyncModel(models[i], staging / std::to_string(i), write_extra);
    }
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
    throw;
  }
  for (size_t i = 0; i < models.size(); ++i) {
    SwapIntoPlace(staging / std::to_string(i),
                  fs::path(output_path) / std::to_string(i));
  }
  SyncToDisk(output_path);
  for (const auto& entry : fs::directory_iterator(output_path)) {
    const std::string name = entry.path().filename().string();
    if (IsModelFolder(entry.path().string()) &&
        std::stoul(name) >= models.size()) {
      fs::remove_all(entry.path());
    }
  }
  fs::remove_all(staging);
}

}  // namespace colmap_ext
