# The CNN anchor detector (paper Sec. 4). libtorch is used here only, and
# only inside .cc files: the public headers of this layer are torch-free.
find_package(Torch REQUIRED)
anchorloc_add_layer(anchors DEPS anchorloc_image Threads::Threads)
target_link_libraries(anchorloc_anchors PRIVATE torch)
