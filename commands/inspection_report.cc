// Writes the inspector's HTML report of a registered video.
#include "exe/inspection_report.h"

int main(int argc, char** argv) { return anchorloc::RunInspectionReport(argc, argv); }
