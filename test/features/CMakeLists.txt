anchorloc_add_tests(features DEPS anchorloc_features)

# Google Benchmark executables (not run by ctest):
#   build/test/features/features_matching_benchmark
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(features_matching_benchmark matching_benchmark.cc)
  target_include_directories(features_matching_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/test)
  target_link_libraries(features_matching_benchmark PRIVATE anchorloc_features
                                                            benchmark::benchmark)
endif()
