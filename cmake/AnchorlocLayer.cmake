# anchorloc_add_layer(NAME DEPS <targets...>)
# One library layer: every lib/<NAME>/*.cc becomes part of target anchorloc_<NAME>.
function(anchorloc_add_layer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
                                      ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cc)
  if(sources)
    add_library(anchorloc_${name} STATIC ${sources})
    target_include_directories(anchorloc_${name} PUBLIC ${PROJECT_SOURCE_DIR}/lib)
    target_link_libraries(anchorloc_${name} PUBLIC ${ARG_DEPS})
  else()
    # A layer with headers only (or none yet) still exists for the layers above it.
    add_library(anchorloc_${name} INTERFACE)
    target_include_directories(anchorloc_${name} INTERFACE ${PROJECT_SOURCE_DIR}/lib)
    target_link_libraries(anchorloc_${name} INTERFACE ${ARG_DEPS})
  endif()
endfunction()

# anchorloc_add_tests(LAYER DEPS <targets...>)
# Every test/<LAYER>/*_test.cc becomes one executable and one CTest named <LAYER>/<stem>.
function(anchorloc_add_tests layer)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
  foreach(test_source ${tests})
    get_filename_component(stem ${test_source} NAME_WE)
    set(target ${layer}_${stem})
    add_executable(${target} ${test_source})
    # A test's own code is glue around the library (built -O3): -O1 compiles
    # it a third faster and costs its run no measurable time.
    target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
    target_link_libraries(${target} PRIVATE ${ARG_DEPS} anchorloc_test_support
                                            GTest::gtest GTest::gtest_main)
    add_test(NAME ${layer}/${stem} COMMAND ${target})
    set_tests_properties(${layer}/${stem} PROPERTIES
      ENVIRONMENT "QT_QPA_PLATFORM=offscreen;ANCHORLOC_BINARY_DIR=${PROJECT_BINARY_DIR}"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endforeach()
endfunction()
