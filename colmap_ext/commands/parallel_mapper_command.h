// `colmap parallel_mapper`: divide-and-conquer SfM over the weighted view
// graph (paper Sec. III.D-III.E) with a final global bundle adjustment.
#pragma once

namespace colmap_ext {

// EXIT_SUCCESS, EXIT_FAILURE for bad input or options, or 130 when
// interrupted (nothing written). Never modifies the database.
int RunParallelMapper(int argc, char** argv);

}  // namespace colmap_ext
