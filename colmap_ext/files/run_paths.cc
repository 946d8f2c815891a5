#include "colmap_ext/files/run_paths.h"

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

fs::path Resolved(const std::string& path) {
  return fs::weakly_canonical(fs::absolute(path));
}

// The first ancestor of `path` (or `path` itself) that exists.
fs::path NearestExisting(fs::path path) {
  while (!fs::exists(path) && path.has_parent_path() &&
         path.parent_path() != path) {
    path = path.parent_path();
  }
  return path;
}

// "" when the process may create files in `folder`, else the system's reason.
std::string NotWritable(const fs::path& folder) {
  if (::access(folder.c_str(), W_OK | X_OK) == 0) return "";
  return std::strerror(errno);
}

void Refuse(const OutputPath& output, const std::string& problem) {
  throw std::runtime_error(output.option + " " + output.path + " " + problem);
}

void CheckNotTheDatabase(const OutputPath& output, const std::string& database) {
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    if (IsSamePath(output.path, database + suffix)) {
      Refuse(output, std::string("is the database") +
                         (*suffix ? std::string(" file ") + database + suffix
                                  : std::string(" (--database_path)")) +
                         "; writing there would destroy it: choose another path");
    }
  }
  if (output.cleared_by_command && IsSameOrInside(database, output.path)) {
    Refuse(output, "holds the database " + database +
                       "; this folder is the command's own: choose an empty or "
                       "new folder");
  }
}

void CheckOutsideImages(const OutputPath& output, const std::string& images) {
  if (images.empty()) return;
  if (IsSameOrInside(output.path, images)) {
    Refuse(output, "is inside the image folder " + images +
                       " (--image_path); COLMAP would take what is written "
                       "there for images: choose a path outside it");
  }
  if (output.cleared_by_command && IsSameOrInside(images, output.path)) {
    Refuse(output, "holds the image folder " + images +
                       "; this folder is the command's own: choose an empty or "
                       "new folder");
  }
}

void CheckKindAndFolder(const OutputPath& output) {
  const bool exists = fs::exists(output.path);
  if (output.kind == PathKind::kFile) {
    if (exists && fs::is_directory(output.path)) {
      Refuse(output, "is a folder; pass a file name (e.g. " +
                         (fs::path(output.path) / "file").string() + ")");
    }
    const fs::path folder = Resolved(output.path).parent_path();
    if (!fs::is_directory(folder)) {
      Refuse(output, "is in the folder " + folder.string() +
                         ", which does not exist; create it first or choose "
                         "another path");
    }
    const std::string reason = NotWritable(folder);
    if (!reason.empty()) {
      Refuse(output, "is in the folder " + folder.string() + ", which cannot "
                     "be written (" + reason + "); choose a writable folder");
    }
    return;
  }
  if (exists && !fs::is_directory(output.path)) {
    Refuse(output, "is a file, not a folder; pass a folder (it is created "
                   "when missing)");
  }
  const fs::path existing = NearestExisting(Resolved(output.path));
  if (!fs::is_directory(existing)) {
    Refuse(output, "cannot be created: " + existing.string() +
                       " is a file, not a folder");
  }
  const std::string reason = NotWritable(existing);
  if (!reason.empty()) {
    Refuse(output, "cannot be written: " + existing.string() + " is not "
                   "writable (" + reason + "); choose a writable folder");
  }
}

}  // namespace

bool IsSameOrInside(const std::string& inner, const std::string& outer) {
  const fs::path in = Resolved(inner);
  const fs::path out = Resolved(outer);
  auto i = in.begin();
  for (auto o = out.begin(); o != out.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator
    if (i == in.end() || *i != *o) return false;
  }
  return true;
}

bool IsSamePath(const std::string& a, const std::string& b) {
  std::error_code error;
  if (fs::exists(a, error) && fs::exists(b, error)) {
    return fs::equivalent(a, b, error);
  }
  return Resolved(a) == Resolved(b);
}

void CheckRunPaths(const RunPaths& paths) {
  for (size_t i = 0; i < paths.outputs.size(); ++i) {
    const OutputPath& output = paths.outputs[i];
    if (output.path.empty()) continue;
    CheckNotTheDatabase(output, paths.database_path);
    CheckOutsideImages(output, paths.image_path);
    CheckKindAndFolder(output);
    for (size_t j = 0; j < i; ++j) {
      const OutputPath& other = paths.outputs[j];
      if (!other.path.empty() && IsSamePath(output.path, other.path)) {
        Refuse(output, "is also " + other.option +
                           "; each output needs a path of its own");
      }
    }
  }
}

std::string ArgumentValue(const int argc, char** argv, const std::string& name) {
  const std::string flag = "--" + name;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == flag && i + 1 < argc) return argv[i + 1];
    if (arg.rfind(flag + "=", 0) == 0) return arg.substr(flag.size() + 1);
  }
  return "";
}

bool CheckDatabaseArgument(const int argc, char** argv) {
  const std::string path = ArgumentValue(argc, argv, "database_path");
  if (path.empty()) return true;
  std::string problem;
  if (fs::is_directory(path)) {
    problem = "is a folder; pass the database file that COLMAP's "
              "feature_extractor created (e.g. " +
              (fs::path(path) / "database.db").string() + ")";
  } else if (!fs::is_directory(Resolved(path).parent_path())) {
    problem = "does not exist (nor does its folder); create it with `colmap "
              "feature_extractor --database_path " + path +
              " --image_path IMAGES`";
  }
  if (problem.empty()) return true;
  std::cerr << "ERROR: --database_path " << path << " " << problem << std::endl;
  return false;
}

}  // namespace colmap_ext
