anchorloc_add_tests(sfm DEPS anchorloc_sfm)
