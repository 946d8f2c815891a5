// Read-only checks of a COLMAP database before COLMAP's Database class opens
// it (which would create a new file, or add tables to a foreign one).
#pragma once

#include <string>

namespace colmap_ext {

// Throws std::runtime_error with a message naming the problem and what to do
// when `path` is missing, not an SQLite file, or lacks COLMAP's tables.
// Never writes to the file.
void CheckColmapDatabase(const std::string& path);

}  // namespace colmap_ext
