# The commands' Run functions. anchor_detect's is a target of its own, the
# only one with libtorch (lib/anchors): the other commands never load it
# (libtorch's CMake config links its libraries even where unused, ~0.7 s CPU
# at every start).
file(GLOB exe_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM exe_sources ${CMAKE_CURRENT_SOURCE_DIR}/anchor_detect.cc
                             ${CMAKE_CURRENT_SOURCE_DIR}/video_register.cc
                             ${CMAKE_CURRENT_SOURCE_DIR}/video_register_frames.cc
                             ${CMAKE_CURRENT_SOURCE_DIR}/video_register_live.cc)
add_library(anchorloc_exe STATIC ${exe_sources})
target_include_directories(anchorloc_exe PUBLIC ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(anchorloc_exe PUBLIC anchorloc_sfm anchorloc_eval anchorloc_inspection
                                           anchorloc_synthetic
                                           Boost::program_options gflags)

add_library(anchorloc_exe_anchor_detect STATIC anchor_detect.cc)
target_link_libraries(anchorloc_exe_anchor_detect PUBLIC anchorloc_exe anchorloc_anchors)

# video_register scores frames with the anchor network (libtorch) too.
add_library(anchorloc_exe_video_register STATIC video_register.cc video_register_frames.cc
                                                 video_register_live.cc)
target_link_libraries(anchorloc_exe_video_register PUBLIC anchorloc_exe anchorloc_anchors
                                                          anchorloc_features anchorloc_video)
