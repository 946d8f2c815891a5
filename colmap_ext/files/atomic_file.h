// Files that appear complete or not at all: everything a command writes
// outside the database goes to a temporary name in the same folder, is
// checked, flushed to disk and renamed over the final name.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace colmap_ext {

// Calls `write` on a stream to a temporary file beside `path`, then, if the
// stream is still good once closed, fsyncs it and renames it to `path` (an
// existing file is replaced in one step). Throws std::runtime_error naming
// `path` and the system's reason (e.g. "No space left on device"); the
// temporary file is removed and an existing `path` is left as it was.
void WriteFileAtomically(const std::string& path,
                         const std::function<void(std::ostream&)>& write);

// fsync() of a file or folder (a folder: so that renames in it are durable).
// Throws std::runtime_error when it cannot be opened or synced.
void SyncToDisk(const std::string& path);

// A temporary name beside `path` that no other process uses: `path`.tmp-PID.
std::string TemporarySibling(const std::string& path);

// True for a file name made by TemporarySibling (NAME.tmp-PID).
bool IsTemporarySiblingName(const std::string& name);

// NAME for a TemporarySibling's name NAME.tmp-PID; any other name as it is.
std::string WithoutTemporarySuffix(const std::string& name);

// Removes the entries of `folder` named like a TemporarySibling (NAME.tmp-PID,
// files or folders) whose NAME `is_own` accepts (all when it is empty): what
// runs killed while writing there left half-written. Call it only when no
// other process writes in `folder`. Returns how many it removed (0 when
// `folder` does not exist).
size_t RemoveTemporarySiblings(
    const std::string& folder,
    const std::function<bool(const std::string& name)>& is_own = nullptr);

}  // namespace colmap_ext
