anchorloc_add_tests(exe DEPS anchorloc_exe)
