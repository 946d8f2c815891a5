// `colmap vlad_hnsw_matcher`: VLAD + HNSW match-pair retrieval (paper Sec.
// III.B-III.D), then COLMAP's matching and geometric verification of exactly
// the retrieved pairs.
#pragma once

namespace colmap_ext {

// The command's entry point, as in COLMAP's command table. Returns
// EXIT_SUCCESS, EXIT_FAILURE for bad input or options, or 130 when
// interrupted (the database is then left unchanged).
int RunVladHnswMatcher(int argc, char** argv);

}  // namespace colmap_ext
