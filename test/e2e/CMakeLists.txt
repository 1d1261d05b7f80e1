# End-to-end tests: render scenes, run the real colmap binary and our commands.
anchorloc_add_tests(e2e DEPS anchorloc_exe anchorloc_anchors)
# The longest test first (CTest starts tests in decreasing COST when it has
# no timings of its own, as on a fresh clone): it builds the shared test-preset
# dataset at the start, while the other slot runs unit tests, instead of
# being the last to finish.
set_tests_properties(e2e/baselines_test PROPERTIES COST 1000)
