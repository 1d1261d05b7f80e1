// The locate_points command: places defects marked in registered frames on
// the part, with their uncertainty and the reference views that see them.
#pragma once

#include "exe/option_manager.h"
#include "inspection/mark_location.h"

namespace anchorloc {

// locate_points --input_path REGISTERED --database_path D --point_list_path
// MARKS --output_path OUT [--reference_image_list_path L]
// [--LocatePoints.<option> V ...]: writes OUT/points.csv, OUT/views.csv,
// OUT/skipped.csv and OUT/marks/ (a COLMAP text model, one point a label).
// Returns 0 if at least one mark was located (or after -h), non-zero on
// error.
int RunLocatePoints(int argc, char** argv);

// Adds the --LocatePoints.<option> keys (inspection_report has them too).
void AddLocatePointsOptions(MarkLocationOptions* options, OptionManager* manager);

}  // namespace anchorloc
