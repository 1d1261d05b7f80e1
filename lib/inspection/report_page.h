// The inspection report's page, compiled in from lib/inspection/report_page/
// (cmake/embed_text.cmake): index.html and report.js.
#pragma once

namespace anchorloc {

extern const char kReportIndexHtml[];
extern const char kReportScript[];

}  // namespace anchorloc
