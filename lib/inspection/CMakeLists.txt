anchorloc_add_layer(inspection DEPS anchorloc_eval anchorloc_sfm)

# The report's page (report_page/), compiled in as strings.
set(page_dir ${CMAKE_CURRENT_SOURCE_DIR}/report_page)
set(page_cc ${CMAKE_CURRENT_BINARY_DIR}/report_page.cc)
add_custom_command(
  OUTPUT ${page_cc}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${page_cc} -DHEADER=inspection/report_page.h
          "-DNAMES=kReportIndexHtml\;kReportScript"
          "-DINPUTS=${page_dir}/index.html\;${page_dir}/report.js"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${page_dir}/index.html ${page_dir}/report.js ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the inspection report's page")
target_sources(anchorloc_inspection PRIVATE ${page_cc})
