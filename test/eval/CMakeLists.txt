anchorloc_add_tests(eval DEPS anchorloc_eval)
