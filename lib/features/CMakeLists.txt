anchorloc_add_layer(features DEPS anchorloc_scene anchorloc_image VLFeat::VLFeat)

# The matching kernels (matching_kernels.cc, and only that file) are compiled
# for the best of AVX-512, AVX2 + FMA or the default ISA that the build host
# runs: a 4000 x 4000 brute-force match takes about 44 / 70 / 140 ms of one
# core (test/features/matching_benchmark.cc). Set ANCHORLOC_MATCHING_ISA=NONE to build binaries for other CPUs.
include(CheckCXXSourceRuns)
set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma")
check_cxx_source_runs([[
  int main() {
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 0 : 1;
  }]] ANCHORLOC_HOST_RUNS_AVX2_FMA)
set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma -mavx512f")
check_cxx_source_runs([[
  int main() {
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
           __builtin_cpu_supports("avx512f") ? 0 : 1;
  }]] ANCHORLOC_HOST_RUNS_AVX512F)
unset(CMAKE_REQUIRED_FLAGS)
if(ANCHORLOC_HOST_RUNS_AVX512F)
  set(matching_isa_default AVX512)
elseif(ANCHORLOC_HOST_RUNS_AVX2_FMA)
  set(matching_isa_default AVX2)
else()
  set(matching_isa_default NONE)
endif()
set(ANCHORLOC_MATCHING_ISA ${matching_isa_default} CACHE STRING
    "Instruction set of the matching kernels: AVX512, AVX2 (with FMA) or NONE")
set_property(CACHE ANCHORLOC_MATCHING_ISA PROPERTY STRINGS AVX512 AVX2 NONE)
if(ANCHORLOC_MATCHING_ISA STREQUAL "AVX512")
  set_source_files_properties(matching_kernels.cc PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-mfma;-mavx512f")
elseif(ANCHORLOC_MATCHING_ISA STREQUAL "AVX2")
  set_source_files_properties(matching_kernels.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
elseif(NOT ANCHORLOC_MATCHING_ISA STREQUAL "NONE")
  message(FATAL_ERROR "ANCHORLOC_MATCHING_ISA must be AVX512, AVX2 or NONE")
endif()
