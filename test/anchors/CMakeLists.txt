anchorloc_add_tests(anchors DEPS anchorloc_anchors anchorloc_exe_anchor_detect)
# The one test that reaches inside the network needs libtorch itself (the
# imported target is visible only in the folder that finds it).
find_package(Torch REQUIRED)
target_link_libraries(anchors_anchor_network_grey_test PRIVATE torch)
