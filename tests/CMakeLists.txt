# End-to-end tests: they drive the built `colmap` on images that
# tools/survey_simulator renders or tools/synthetic_database generates.

set(E2E_ENV "BUILD_DIR=${CMAKE_BINARY_DIR};COLMAP=$<TARGET_FILE:colmap_exe>;SURVEY_SIMULATOR=$<TARGET_FILE:survey_simulator>;SYNTHETIC_DATABASE=$<TARGET_FILE:synthetic_database>;GEOREFERENCE_TOOL=$<TARGET_FILE:georeference_tool>")
foreach(test e2e_survey_simulator e2e_vlad_hnsw_matcher vlad_hnsw_bad_input e2e_parallel_mapper
             crash_safety database_faults fuzz_database mpi_distributed quality_report
             e2e_dense_mapping retrieval_presets user_habits install options_doc pair_matrix_small
             e2e_georeference)
  add_test(NAME ${test} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${test}.sh)
  set_tests_properties(${test} PROPERTIES ENVIRONMENT "${E2E_ENV}" TIMEOUT 900)
endforeach()
