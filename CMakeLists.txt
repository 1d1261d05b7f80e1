cmake_minimum_required(VERSION 3.20)
project(anchorloc VERSION 0.1.0 LANGUAGES C CXX)

# Localizes every frame of an inspection video against a COLMAP 3.8 model.
# Layers (each one CMake target, linking only to layers below it):
#   util -> geometry -> scene -> synthetic/features -> estimators -> sfm -> eval -> exe

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ANCHORLOC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ANCHORLOC_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

add_compile_options(-Wall -Wextra)
if(ANCHORLOC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(glog REQUIRED)
find_package(gflags REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)

include(cmake/AnchorlocLayer.cmake)

add_subdirectory(lib)
add_subdirectory(commands)

if(ANCHORLOC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(test)
endif()
