anchorloc_add_layer(scene DEPS anchorloc_geometry SQLite::SQLite3)
