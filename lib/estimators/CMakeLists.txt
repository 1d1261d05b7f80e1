anchorloc_add_layer(estimators DEPS anchorloc_scene Ceres::ceres)
