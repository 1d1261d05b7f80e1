anchorloc_add_tests(synthetic DEPS anchorloc_synthetic)

# Rendering speed of the inspection scene (a plain executable, not a test).
add_executable(render_benchmark render_benchmark.cc)
target_link_libraries(render_benchmark PRIVATE anchorloc_synthetic)

# Difficulty figures of a dataset from colmap's outputs (measure_difficulty.sh).
add_executable(inspection_metrics inspection_metrics.cc)
target_link_libraries(inspection_metrics PRIVATE anchorloc_synthetic)
