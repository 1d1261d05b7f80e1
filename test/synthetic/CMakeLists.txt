anchorloc_add_tests(synthetic DEPS anchorloc_synthetic)

# Rendering speed of the inspection scene (a plain executable, not a test).
add_executable(render_benchmark render_benchmark.cc)
target_link_libraries(render_benchmark PRIVATE anchorloc_synthetic)
