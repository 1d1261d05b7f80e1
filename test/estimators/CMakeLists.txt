anchorloc_add_tests(estimators DEPS anchorloc_estimators)

# Google Benchmark executables, built but not run by ctest
# (scripts/benchmark_core.sh builds and runs them):
#   build/test/estimators/estimators_<name>_benchmark for benchmarks/<name>_benchmark.cc
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB estimator_benchmarks CONFIGURE_DEPENDS
       ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/*_benchmark.cc)
  foreach(benchmark_source ${estimator_benchmarks})
    get_filename_component(stem ${benchmark_source} NAME_WE)
    add_executable(estimators_${stem} ${benchmark_source})
    target_include_directories(estimators_${stem} PRIVATE ${PROJECT_SOURCE_DIR}/test)
    target_link_libraries(estimators_${stem} PRIVATE anchorloc_estimators
                                                     benchmark::benchmark)
  endforeach()
endif()
