// The rows of a block's images on their way from the survey database to a
// rank's scratch database (scratch_matcher.h): read on rank 0 into the wire
// format, copied byte for byte into the scratch file on the rank, and the
// scratch file's own life (a per-process name, removed when a killed rank
// left it).
#pragma once

#include <set>
#include <string>

#include "base/database.h"
#include "colmap_ext/database/sqlite_connection.h"
#include "colmap_ext/mpi/wire_format.h"
#include "retrieval/types.h"

namespace colmap_ext {

// The images of `pairs`, and an SQL list "(1,2,3)" of ids.
std::set<colmap::image_t> ImagesOf(const retrieval::ImageIdPairs& pairs);
std::string ImageIdList(const std::set<colmap::image_t>& ids);

// Appends the rows of the cameras, images, keypoints and descriptors of
// `images` in `survey` (each table: a row count, then the rows' values).
// Throws std::runtime_error naming `database_path` when a read fails.
void AppendImageRows(SqliteConnection* survey, const std::string& database_path,
                     const std::set<colmap::image_t>& images, ByteWriter* writer);

// Keeps the block's images in the scratch database, drops the others and
// inserts the rows that AppendImageRows wrote, in one transaction.
void LoadImages(const retrieval::ImageIdPairs& pairs, ByteReader* rows,
                const std::string& scratch_path, SqliteConnection* sql);

// A new scratch file name for this process, after removing the scratch files
// of ranks that were killed (kill -9 leaves them behind).
std::string NewScratchPath();

}  // namespace colmap_ext
