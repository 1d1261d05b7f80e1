anchorloc_add_layer(eval DEPS anchorloc_estimators)
# Plots are drawn with Debian's cairo (libcairo2-dev); cairo.h stays inside plot.cc.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
target_link_libraries(anchorloc_eval PRIVATE PkgConfig::CAIRO)
