colmap_ext_add_library(colmap_ext_retrieval
  SOURCES codebook.cc descriptor_matching.cc global_index.cc pair_retriever.cc pair_selection.cc topup_pairs.cc
          pair_pretest.cc pca_projection.cc position_priors.cc expansion_pairs.cc vlad.cc
  LINK faiss BLAS::BLAS LAPACK::LAPACK OpenMP::OpenMP_CXX ${COLMAP_LIBRARIES})
target_compile_definitions(colmap_ext_retrieval PUBLIC OPENMP_ENABLED)

colmap_ext_add_test(codebook_test SOURCES codebook_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(descriptor_matching_test SOURCES descriptor_matching_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(vlad_test SOURCES vlad_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(global_index_test SOURCES global_index_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(pair_selection_test SOURCES pair_selection_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(pca_projection_test SOURCES pca_projection_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(expansion_pairs_test SOURCES expansion_pairs_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(position_priors_test SOURCES position_priors_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(pair_retriever_test SOURCES pair_retriever_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(pair_pretest_test SOURCES pair_pretest_test.cc LINK colmap_ext_retrieval)
colmap_ext_add_test(topup_pairs_test SOURCES topup_pairs_test.cc LINK colmap_ext_retrieval)

# Not a test: the measurement behind the index defaults (README).
add_executable(global_index_bench global_index_bench.cc)
target_link_libraries(global_index_bench PRIVATE colmap_ext_retrieval)

# Not a test: the per-image cost of nearest-word assignment and aggregation.
add_executable(vlad_bench vlad_bench.cc)
target_link_libraries(vlad_bench PRIVATE colmap_ext_retrieval)

