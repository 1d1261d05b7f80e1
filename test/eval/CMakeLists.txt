# The plot tests read PNGs back with libpng to check what was drawn.
anchorloc_add_tests(eval DEPS anchorloc_eval PNG::PNG)
