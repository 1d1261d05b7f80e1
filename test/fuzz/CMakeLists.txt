# libFuzzer harnesses (-DANCHORLOC_FUZZ=ON, clang): each <name>_fuzzer.cc
# becomes the executable fuzz_<name>. The libraries are already compiled with
# -fsanitize=fuzzer-no-link,address,undefined (top CMakeLists.txt); only the
# harnesses link libFuzzer. Run them all with scripts/fuzz.sh SECONDS.
add_library(anchorloc_fuzz_support STATIC fuzz_support.cc)
target_link_libraries(anchorloc_fuzz_support PUBLIC anchorloc_util)
target_include_directories(anchorloc_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(anchorloc_fuzz_support PRIVATE
  ANCHORLOC_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

# anchorloc_add_fuzzer(NAME DEPS <targets...> [SOURCES <extra .cc>...])
function(anchorloc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS;SOURCES" ${ARGN})
  add_executable(fuzz_${name} ${name}_fuzzer.cc ${ARG_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE anchorloc_fuzz_support ${ARG_DEPS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY ANCHORLOC_FUZZERS fuzz_${name})
endfunction()

anchorloc_add_fuzzer(model_binary DEPS anchorloc_scene)
anchorloc_add_fuzzer(model_text DEPS anchorloc_scene)
anchorloc_add_fuzzer(database_blobs DEPS anchorloc_scene SQLite::SQLite3)
# The readers' sources are compiled into their harnesses where the rest of the
# layer would pull in much more: trajectory_io.cc needs only scene (not Ceres
# and cairo), anchor_io.cc only util (not libtorch).
anchorloc_add_fuzzer(tum_trajectory DEPS anchorloc_scene
                     SOURCES ${PROJECT_SOURCE_DIR}/lib/eval/trajectory_io.cc
                             ${PROJECT_SOURCE_DIR}/lib/eval/trajectory.cc)
anchorloc_add_fuzzer(anchor_lists DEPS anchorloc_sfm
                     SOURCES ${PROJECT_SOURCE_DIR}/lib/anchors/anchor_io.cc)
anchorloc_add_fuzzer(registration_state DEPS anchorloc_sfm)

get_property(fuzzers GLOBAL PROPERTY ANCHORLOC_FUZZERS)
add_custom_target(anchorloc_fuzzers DEPENDS ${fuzzers})
