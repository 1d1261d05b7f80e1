// The inspection_report command: the inspector's HTML report of a
// registered video, with static figures and the coverage tables.
#pragma once

namespace anchorloc {

// inspection_report --input_path REGISTERED --reference_path REF
// [--point_list_path MARKS] [--image_path IMAGES] --output_path REPORT_DIR
// [--Coverage.<option> V ...] [--LocatePoints.<option> V ...]: writes
// REPORT_DIR (see WriteInspectionReport) through a temporary folder. Returns
// 0 once written (or after -h), non-zero on error.
int RunInspectionReport(int argc, char** argv);

}  // namespace anchorloc
