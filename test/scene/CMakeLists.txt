anchorloc_add_tests(scene DEPS anchorloc_scene)
