anchorloc_add_tests(image DEPS anchorloc_image)
