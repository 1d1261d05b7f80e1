anchorloc_add_layer(features DEPS anchorloc_scene)

# The descriptor-matching GEMM (matching_kernels.cc, and only it) is compiled
# for AVX2 + FMA when the build host runs both: about 2.5x faster matching.
# Turn off to build binaries for older CPUs.
include(CheckCXXSourceRuns)
set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma")
check_cxx_source_runs([[
  int main() {
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 0 : 1;
  }]] ANCHORLOC_HOST_RUNS_AVX2_FMA)
unset(CMAKE_REQUIRED_FLAGS)
option(ANCHORLOC_AVX2_MATCHING "Compile the matching GEMM for AVX2 + FMA"
       ${ANCHORLOC_HOST_RUNS_AVX2_FMA})
if(ANCHORLOC_AVX2_MATCHING)
  set_source_files_properties(matching_kernels.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
endif()
