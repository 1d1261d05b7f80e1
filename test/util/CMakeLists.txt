anchorloc_add_tests(util DEPS anchorloc_util)
