// One check, before a command does any work, of every path it will write:
// an output never replaces or lands inside an input (the database, its
// SQLite side files, the image folder), its folder exists and can be written,
// and a path that must be a file is not a folder (and the other way round).
// Nothing here writes.
#pragma once

#include <string>
#include <vector>

namespace colmap_ext {

enum class PathKind { kFile, kFolder };

struct OutputPath {
  // The option as the user passes it, e.g. "--VladHnswMatching.summary_path".
  std::string option;
  // Empty: the run writes nothing there.
  std::string path;
  PathKind kind = PathKind::kFile;
  // A folder the command removes its own earlier files from (the workspace):
  // it must not hold the database or the images either.
  bool cleared_by_command = false;
};

struct RunPaths {
  std::string database_path;
  // Empty for a command without --image_path.
  std::string image_path;
  std::vector<OutputPath> outputs;
};

// Throws std::runtime_error naming the option, the problem and what to do
// when an output is the database or one of its -wal / -shm / -journal files,
// is the image folder or inside it, is of the wrong kind (a folder where a
// file is written or the other way round), lies in a folder that does not
// exist (files) or cannot be written, or is the same path as another output.
void CheckRunPaths(const RunPaths& paths);

// True when `inner` is `outer` or lies inside it (paths compared after
// resolving symbolic links and "..", also for paths that do not exist yet).
bool IsSameOrInside(const std::string& inner, const std::string& outer);

// True when both name one file: the same resolved path, or one file through
// two hard links.
bool IsSamePath(const std::string& a, const std::string& b);

// The value of `--name VALUE` or `--name=VALUE` in argv, or "" without it:
// for the checks that must run before COLMAP's OptionManager::Parse, which
// exits the process on them with a bare "Check failed".
std::string ArgumentValue(int argc, char** argv, const std::string& name);

// Before OptionManager::Parse: false, after an ERROR naming the problem, when
// --database_path names a folder or lies in a folder that does not exist.
[[nodiscard]] bool CheckDatabaseArgument(int argc, char** argv);

}  // namespace colmap_ext
