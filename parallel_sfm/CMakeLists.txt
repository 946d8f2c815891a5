colmap_ext_add_library(colmap_ext_parallel_sfm
  SOURCES cluster_mapper.cc georeference.cc global_refinement.cc refinement_steps.cc refinement_log.cc model_merger.cc
          parallel_mapper.cc partition.cc tie_points.cc view_graph.cc
  LINK OpenMP::OpenMP_CXX ${COLMAP_LIBRARIES})
target_compile_definitions(colmap_ext_parallel_sfm PUBLIC OPENMP_ENABLED)

colmap_ext_add_test(view_graph_test SOURCES view_graph_test.cc LINK colmap_ext_parallel_sfm)
colmap_ext_add_test(partition_test SOURCES partition_test.cc LINK colmap_ext_parallel_sfm)
colmap_ext_add_test(model_merger_test SOURCES model_merger_test.cc LINK colmap_ext_parallel_sfm)
colmap_ext_add_test(tie_points_test SOURCES tie_points_test.cc LINK colmap_ext_parallel_sfm)
colmap_ext_add_test(global_refinement_test SOURCES global_refinement_test.cc LINK colmap_ext_parallel_sfm)
colmap_ext_add_test(cluster_mapper_test SOURCES cluster_mapper_test.cc LINK colmap_ext_parallel_sfm)
colmap_ext_add_test(georeference_test SOURCES georeference_test.cc LINK colmap_ext_parallel_sfm)
