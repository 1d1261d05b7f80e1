anchorloc_add_layer(estimators DEPS anchorloc_features Ceres::ceres)
