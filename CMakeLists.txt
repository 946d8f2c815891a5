# colmap_ext: a COLMAP 3.8 extension for large UAV surveys -- the commands
# vlad_hnsw_matcher (VLAD + HNSW pair retrieval, then COLMAP's matching) and
# parallel_mapper (view-graph partition, clusters mapped in parallel, merge,
# final bundle adjustment), in one process or over MPI ranks.
# Built by scripts/setup.sh against a COLMAP 3.8 build cached outside the
# work tree; see README.md.
cmake_minimum_required(VERSION 3.16)
project(colmap_ext LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# COLMAP 3.8, installed into the cache by scripts/setup.sh.
set(COLMAP_SOURCE_DIR "" CACHE PATH "Patched COLMAP 3.8 source tree (for exe/*.cc)")
find_package(COLMAP 3.8 REQUIRED)
if(NOT EXISTS "${COLMAP_SOURCE_DIR}/src/exe/colmap.cc")
  message(FATAL_ERROR "COLMAP_SOURCE_DIR must point at the patched COLMAP 3.8 "
                      "sources; run scripts/setup.sh")
endif()
find_package(faiss REQUIRED)
find_package(BLAS REQUIRED)
find_package(LAPACK REQUIRED)
find_package(OpenMP REQUIRED)
find_package(GTest REQUIRED)
find_package(SQLite3 REQUIRED)
# MPI is optional: without it both commands run in one process, and refuse
# to start as several ranks of an mpirun job.
find_package(MPI COMPONENTS CXX)

include(cmake/ColmapExtHelper.cmake)
enable_testing()

# COLMAP's headers use its own include layout ("base/database.h").
include_directories(${CMAKE_SOURCE_DIR} ${COLMAP_INCLUDE_DIRS})
link_directories(${COLMAP_LINK_DIRS})
add_compile_options(-Wall)

add_subdirectory(common)
add_subdirectory(retrieval)
add_subdirectory(parallel_sfm)
add_subdirectory(colmap_ext)
add_subdirectory(tools)
add_subdirectory(tests)
