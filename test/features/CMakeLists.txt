anchorloc_add_tests(features DEPS anchorloc_features)
# The comparison with real colmap renders its images with the synthetic layer.
target_link_libraries(features_colmap_matching_test PRIVATE anchorloc_synthetic)
target_link_libraries(features_colmap_sift_test PRIVATE anchorloc_synthetic)

# Times our matcher on one pair of a COLMAP database (scripts/benchmark_matching.sh).
add_executable(features_match_database_pair match_database_pair.cc)
target_link_libraries(features_match_database_pair PRIVATE anchorloc_features)

add_executable(features_render_test_scene render_test_scene.cc)
target_link_libraries(features_render_test_scene PRIVATE anchorloc_synthetic)

# Google Benchmark executables (not run by ctest):
#   build/test/features/features_matching_benchmark
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(features_matching_benchmark matching_benchmark.cc)
  target_include_directories(features_matching_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/test)
  target_link_libraries(features_matching_benchmark PRIVATE anchorloc_features
                                                            benchmark::benchmark)
endif()

# Recall of our retrieval against colmap's (scripts/benchmark_retrieval.sh).
add_executable(features_retrieval_recall retrieval_recall.cc)
target_link_libraries(features_retrieval_recall PRIVATE anchorloc_sfm anchorloc_eval)
