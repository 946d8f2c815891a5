#include "colmap_ext/files/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace colmap_ext {
namespace {

namespace fs = std::filesystem;

std::runtime_error SystemError(const std::string& what, const std::string& path,
                               const int error) {
  return std::runtime_error(what + " " + path + ": " + std::strerror(error));
}

std::string ParentFolder(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

}  // namespace

std::string TemporarySibling(const std::string& path) {
  return path + ".tmp-" + std::to_string(::getpid());
}

bool IsTemporarySiblingName(const std::string& name) {
  const size_t mark = name.rfind(".tmp-");
  return mark != std::string::npos && mark != 0 && mark + 5 != name.size() &&
         name.find_first_not_of("0123456789", mark + 5) == std::string::npos;
}

std::string WithoutTemporarySuffix(const std::string& name) {
  return IsTemporarySiblingName(name) ? name.substr(0, name.rfind(".tmp-")) : name;
}

size_t RemoveTemporarySiblings(
    const std::string& folder,
    const std::function<bool(const std::string& name)>& is_own) {
  std::error_code error;
  if (!fs::is_directory(folder, error)) return 0;
  std::vector<fs::path> leftovers;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (IsTemporarySiblingName(name) &&
        (!is_own || is_own(WithoutTemporarySuffix(name)))) {
      leftovers.push_back(entry.path());
    }
  }
  for (const fs::path& path : leftovers) fs::remove_all(path);
  if (!leftovers.empty()) SyncToDisk(folder);
  return leftovers.size();
}

void SyncToDisk(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw SystemError("cannot open", path, errno);
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  // Some file systems do not sync folders (EINVAL); the rename is then as
  // durable as they make it.
  if (rc != 0 && error != EINVAL) throw SystemError("cannot sync", path, error);
}

void WriteFileAtomically(const std::string& path,
                         const std::function<void(std::ostream&)>& write) {
  const std::string tmp = TemporarySibling(path);
  try {
    {
      std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
      if (!file) throw SystemError("cannot create", tmp, errno);
      errno = 0;
      write(file);
      file.close();
      // A full disk shows up as a failed write or close.
      if (!file) throw SystemError("cannot write", path, errno ? errno : EIO);
    }
    SyncToDisk(tmp);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      throw SystemError("cannot rename " + tmp + " to", path, errno);
    }
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
  SyncToDisk(ParentFolder(path));
}

}  // namespace colmap_ext
