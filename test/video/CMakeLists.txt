anchorloc_add_tests(video DEPS anchorloc_video)
