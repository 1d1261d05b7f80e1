anchorloc_add_layer(image DEPS anchorloc_util PNG::PNG FreeImage::FreeImage)
