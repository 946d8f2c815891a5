// Checks of a COLMAP database before COLMAP's Database class opens it: that
// class creates a missing file, adds its tables to a foreign one, aborts the
// process on a blob of the wrong size (CHECK) and exits it on any SQLite
// error (a lock, a read-only file). Nothing here writes to the file.
#pragma once

#include <string>

namespace colmap_ext {

// What the command will do with the database.
enum class DatabaseAccess { kRead, kWrite };

struct DatabaseCheckOptions {
  DatabaseAccess access = DatabaseAccess::kRead;
  // Seconds to wait for a lock that another process holds, here and for every
  // statement of COLMAP's Database afterwards.
  double lock_timeout = 60;
  // Read every keypoint blob and require finite values (matching and mapping
  // use them all; retrieval reads only a few).
  bool check_keypoint_values = false;
  // Read every two-view geometry and require its inlier indices to name
  // existing keypoints (the mapper's view graph reads them all).
  bool check_match_indices = false;
};

// Throws std::runtime_error with a message naming the problem (the image or
// pair, for bad rows) and what to do when `path` is missing, not an SQLite
// file, not a COLMAP 3.8 database, locked by another process for longer than
// the timeout, read-only although `access` is kWrite, or holds rows that
// COLMAP's reader would abort on. Prints a WARNING for rows COLMAP ignores.
// Then makes COLMAP's Database connections wait `lock_timeout` for locks and
// sync the database durably (UseColmapConnectionSettings).
void CheckColmapDatabase(const std::string& path,
                         const DatabaseCheckOptions& options);

// Makes the COLMAP Database connections this process opens from now on wait
// up to `lock_timeout` seconds for a lock another connection holds, and sync
// durably (patches/0004). Stock COLMAP waits for none, and SQLITE3_CALL exits
// the process on a locked database: every process that opens one calls this
// first (CheckColmapDatabase does; an MPI rank that skips the check must).
void UseColmapConnectionSettings(double lock_timeout);

// CheckColmapDatabase, then "Database check: <seconds>s" on stdout.
void CheckColmapDatabaseTimed(const std::string& path,
                              const DatabaseCheckOptions& options);

}  // namespace colmap_ext
