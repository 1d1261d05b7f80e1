anchorloc_add_layer(synthetic DEPS anchorloc_scene PNG::PNG)
