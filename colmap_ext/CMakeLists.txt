colmap_ext_add_library(colmap_ext_commands
  SOURCES files/atomic_file.cc matching/block_matcher.cc matching/colmap_matcher.cc matching/exact_matcher.cc matching/block_pretester.cc mpi/cluster_jobs.cc commands/command_util.cc commands.cc database/database_check.cc
          database/database_content_check.cc database/database_feature_source.cc database/prior_frame.cc database/sqlite_connection.cc
          files/interrupt.cc reporting/json_writer.cc mapping/mapping_priors.cc mapping/mapping_setup.cc mapping/mapping_workspace.cc matching/matching_controller.cc matching/matching_stages.cc
          mapping/model_output.cc mpi/mpi_jobs.cc
          mpi/mpi_session.cc matching/pair_matching.cc commands/parallel_mapper_command.cc reporting/quality_report.cc
          reporting/retrieval_log.cc files/run_paths.cc reporting/run_summary.cc mpi/scratch_matcher.cc mpi/scratch_rows.cc
          options/parallel_mapper_options.cc database/view_graph_reader.cc commands/vlad_hnsw_matcher.cc
          options/vlad_hnsw_options.cc
  LINK colmap_ext_retrieval colmap_ext_parallel_sfm SQLite::SQLite3
       ${COLMAP_LIBRARIES})
if(MPI_CXX_FOUND)
  target_compile_definitions(colmap_ext_commands PRIVATE COLMAP_EXT_WITH_MPI)
  target_link_libraries(colmap_ext_commands PUBLIC MPI::MPI_CXX)
endif()

# The `colmap` executable: COLMAP's own exe/*.cc (those not in libcolmap),
# with our commands registered by patches/0001.
set(COLMAP_EXE_DIR ${COLMAP_SOURCE_DIR}/src/exe)
add_executable(colmap_exe
  ${COLMAP_EXE_DIR}/colmap.cc ${COLMAP_EXE_DIR}/database.cc
  ${COLMAP_EXE_DIR}/gui.cc ${COLMAP_EXE_DIR}/image.cc
  ${COLMAP_EXE_DIR}/model.cc ${COLMAP_EXE_DIR}/mvs.cc
  ${COLMAP_EXE_DIR}/vocab_tree.cc)
target_compile_definitions(colmap_exe PRIVATE COLMAP_EXT_ENABLED OPENMP_ENABLED)
target_link_libraries(colmap_exe PRIVATE colmap_ext_commands ${COLMAP_LIBRARIES})
set_target_properties(colmap_exe PROPERTIES OUTPUT_NAME colmap
                      RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# The report tool where the binary looks for it (colmap_ext/reporting/quality_report.h):
# beside the build tree's colmap, and under the install prefix.
configure_file(${PROJECT_SOURCE_DIR}/tools/quality_report.py
               ${CMAKE_BINARY_DIR}/share/colmap_ext/quality_report.py COPYONLY)
install(TARGETS colmap_exe RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/tools/quality_report.py
        DESTINATION share/colmap_ext)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION share/doc/colmap_ext)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION share/doc/colmap_ext)

colmap_ext_add_test(vlad_hnsw_options_test SOURCES options/vlad_hnsw_options_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(atomic_file_test SOURCES files/atomic_file_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(model_output_test SOURCES mapping/model_output_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(run_paths_test SOURCES files/run_paths_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(database_check_test SOURCES database/database_check_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(mapping_workspace_test SOURCES mapping/mapping_workspace_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(parallel_mapper_options_test SOURCES options/parallel_mapper_options_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(option_registry_test SOURCES options/option_registry_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(scratch_matcher_test SOURCES mpi/scratch_matcher_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(mpi_jobs_test SOURCES mpi/mpi_jobs_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(json_writer_test SOURCES reporting/json_writer_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(pair_matching_test SOURCES matching/pair_matching_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(block_pretester_test SOURCES matching/block_pretester_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(exact_matcher_test SOURCES matching/exact_matcher_test.cc
                    LINK colmap_ext_commands)
colmap_ext_add_test(view_graph_reader_test SOURCES database/view_graph_reader_test.cc
                    LINK colmap_ext_commands)

# Not a test: where a pair's matching time goes, COLMAP's FLANN vs ours.
add_executable(pair_matching_bench matching/pair_matching_bench.cc)
target_link_libraries(pair_matching_bench PRIVATE colmap_ext_commands)
