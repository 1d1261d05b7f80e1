anchorloc_add_layer(util DEPS glog::glog Eigen3::Eigen Threads::Threads)
