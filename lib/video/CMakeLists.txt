anchorloc_add_layer(video DEPS anchorloc_image PkgConfig::LIBAV)
