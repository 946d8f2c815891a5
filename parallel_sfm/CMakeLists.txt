colmap_ext_add_library(colmap_ext_parallel_sfm
  SOURCES partition.cc view_graph.cc
  LINK ${COLMAP_LIBRARIES})

colmap_ext_add_test(view_graph_test SOURCES view_graph_test.cc LINK colmap_ext_parallel_sfm)
colmap_ext_add_test(partition_test SOURCES partition_test.cc LINK colmap_ext_parallel_sfm)
