cmake_minimum_required(VERSION 3.20)
project(anchorloc VERSION 0.1.0 LANGUAGES C CXX)

# Localizes every frame of an inspection video against a COLMAP 3.8 model.
# Layers (each one CMake target, linking only to layers below it):
#   util -> geometry -> scene -> features -> estimators -> sfm -> eval -> exe
#   util -> image (bitmaps, PNG) -> anchors (the CNN; libtorch) -> exe
#   scene + image -> synthetic (the renderer) -> exe

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ANCHORLOC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ANCHORLOC_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(ANCHORLOC_FUZZ "Build the libFuzzer harnesses of test/fuzz (clang; implies ASan + UBSan)" OFF)

add_compile_options(-Wall -Wextra)
if(ANCHORLOC_SANITIZE OR ANCHORLOC_FUZZ)
  # Any undefined behaviour aborts (UBSan would otherwise print and go on, and
  # a test or fuzz run would still pass).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(ANCHORLOC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ANCHORLOC_FUZZ needs clang, e.g. -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage feedback for libFuzzer in every library; only the harnesses link
  # libFuzzer's main (test/fuzz/CMakeLists.txt), so unit tests still link.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(glog REQUIRED)
find_package(gflags REQUIRED)
find_package(PNG REQUIRED)
# VLFeat (Debian's libvlfeat-dev, no CMake or pkg-config files): SIFT as
# colmap extracts it on the CPU.
find_path(VLFEAT_INCLUDE_DIR vl/sift.h REQUIRED)
find_library(VLFEAT_LIBRARY NAMES vl REQUIRED)
# FreeImage (Debian's libfreeimage-dev, no CMake files): the pixel operations
# of colmap's image reader (image/bitmap_ops).
find_path(FREEIMAGE_INCLUDE_DIR FreeImage.h REQUIRED)
find_library(FREEIMAGE_LIBRARY NAMES freeimage REQUIRED)
add_library(FreeImage::FreeImage UNKNOWN IMPORTED)
set_target_properties(FreeImage::FreeImage PROPERTIES IMPORTED_LOCATION "${FREEIMAGE_LIBRARY}"
                      INTERFACE_INCLUDE_DIRECTORIES "${FREEIMAGE_INCLUDE_DIR}")
# FFmpeg's libraries (Debian's libavformat-dev, libavcodec-dev, libswscale-dev):
# videos decoded in process (video/video_reader).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
add_library(VLFeat::VLFeat UNKNOWN IMPORTED)
set_target_properties(VLFeat::VLFeat PROPERTIES IMPORTED_LOCATION "${VLFEAT_LIBRARY}"
                      INTERFACE_INCLUDE_DIRECTORIES "${VLFEAT_INCLUDE_DIR}")
find_package(Threads REQUIRED)

include(cmake/AnchorlocLayer.cmake)

include(GNUInstallDirs)
add_subdirectory(lib)
add_subdirectory(commands)

# Installed: the commands (bin/), the scripts a user runs on their own data
# without this source tree (share/anchorloc/scripts/; they need only colmap),
# and the documentation. `cmake --install build --prefix P`, or the Debian
# package: `cpack -G DEB --config build/CPackConfig.cmake`.
install(PROGRAMS scripts/build_reference.sh scripts/reference_labels.sh
                 scripts/baseline_colmap.sh scripts/prepare_real_data.sh
                 scripts/localize_images.sh scripts/make_reference_dir.sh
                 scripts/batch_localize.sh scripts/refine_reference_intrinsics.sh
        DESTINATION ${CMAKE_INSTALL_DATADIR}/anchorloc/scripts)
# Sourced by build_reference.sh and localize_images.sh from their folder.
install(FILES scripts/colmap_functions.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/anchorloc/scripts)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES README.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_PACKAGE_NAME anchorloc)
set(CPACK_PACKAGE_VENDOR "anchorloc developers")
set(CPACK_PACKAGE_CONTACT "anchorloc developers <anchorloc@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Video-based camera localization against a COLMAP model (anchor views, recursive registration)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# The shared libraries the commands link (Ceres, glog, libtorch, ...) become
# dependencies on their Debian packages through dpkg-shlibdeps; colmap and
# sqlite3 are the programs the scripts run.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# libjs-three: inspection_report copies three.js into its reports.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "colmap, sqlite3, libjs-three")
# Videos (localize_images.sh --video_path) and batches on a cluster
# (batch_localize.sh --slurm 1).
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "ffmpeg, slurm-client")
include(CPack)

if(ANCHORLOC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(test)
endif()
if(ANCHORLOC_FUZZ)
  add_subdirectory(test/fuzz)
endif()
