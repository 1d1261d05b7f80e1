# End-to-end tests: render scenes, run the real colmap binary and our commands.
anchorloc_add_tests(e2e DEPS anchorloc_exe anchorloc_anchors)
