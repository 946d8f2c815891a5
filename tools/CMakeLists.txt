# Tools for users and for the tests and benchmarks: the survey simulator
# (rendered UAV surveys with ground truth; the first stage of
# scripts/demo.sh) and synthetic_database (feature databases of any size
# without rendering, for the scaling benchmark); the Python tools beside
# them use the standard library only.
add_subdirectory(survey_simulator)

find_package(Boost REQUIRED COMPONENTS program_options)
add_executable(synthetic_database synthetic_database.cc)
target_link_libraries(synthetic_database PRIVATE colmap_ext_simulator
  Boost::program_options)

# gcp_check.py (ground control points against a model) on a hand-made model.
add_test(NAME gcp_check_test
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/gcp_check_test.py)
# prefix_study.py (depth, feedback and oracle rules over a ranking) on a
# hand-made strip.
add_test(NAME prefix_study_test
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/prefix_study_test.py)
# expansion_study.py (match-graph expansion rules simulated on an exhaustive
# database) on a hand-made one.
add_test(NAME expansion_study_test
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/expansion_study_test.py)
# model_stats.py (camera centres, the error's ring profile) on hand-made
# blocks.
add_test(NAME model_stats_test
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/model_stats_test.py)
# footprint_overlap.py (pairs scored against the true footprints) on three
# hand-made nadir cameras.
add_test(NAME footprint_overlap_test
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/footprint_overlap_test.py)
# quality_report.py's match-graph layout for surveys without priors, on
# hand-made blocks.
add_test(NAME quality_report_test
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/quality_report_test.py)
# perf_phases.py (a mapping run's CPU time by stage and step) on hand-written
# perf stacks.
add_test(NAME perf_phases_test
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/perf_phases_test.py)

# Position priors of a generated survey (GPS noise, outliers, drifting
# heights) and a georeferenced model's distance to the truth with no
# alignment (tests/e2e_georeference.sh, scripts/bench_georeference.sh).
add_executable(georeference_tool georeference_tool.cc)
target_link_libraries(georeference_tool PRIVATE colmap_ext_simulator
  Boost::program_options)
