# Shared helpers for tests: temporary folders, running the colmap binary, file hashing.
add_library(anchorloc_test_support STATIC support/test_support.cc support/help_checks.cc)
target_include_directories(anchorloc_test_support PUBLIC ${PROJECT_SOURCE_DIR}/test
                                                         ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(anchorloc_test_support PUBLIC anchorloc_util GTest::gtest)

add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(image)
add_subdirectory(scene)
add_subdirectory(synthetic)
add_subdirectory(anchors)
add_subdirectory(features)
add_subdirectory(estimators)
add_subdirectory(sfm)
add_subdirectory(inspection)
add_subdirectory(eval)
add_subdirectory(exe)
add_subdirectory(e2e)
