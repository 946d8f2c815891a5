// Row-by-row checks of a COLMAP database's content against what COLMAP 3.8's
// readers CHECK or silently assume (blob sizes, camera models, references
// between tables), so that a damaged row gives a message naming the image or
// pair instead of an abort or a crash deep inside COLMAP.
#pragma once

#include <string>

#include "colmap_ext/database/sqlite_connection.h"

namespace colmap_ext {

struct ContentCheckOptions {
  // Read every keypoint blob: all values finite.
  bool keypoint_values = false;
  // Read every two-view geometry blob: inlier indices < keypoints per image.
  bool match_indices = false;
};

// Throws std::runtime_error naming the first bad row of `path` and how to
// mend it. Rows that refer to images not in the database (COLMAP ignores
// them) only give one WARNING line with their count.
void CheckDatabaseContent(const std::string& path,
                          const ContentCheckOptions& options,
                          SqliteConnection* db);

}  // namespace colmap_ext
