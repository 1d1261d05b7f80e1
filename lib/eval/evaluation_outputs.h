// The report folder of a trajectory evaluation, written in one call.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "eval/evaluation_plots.h"
#include "eval/evaluation_report.h"

namespace anchorloc {

// File names inside the report folder.
inline constexpr const char* kMetricsFile = "metrics.json";
inline constexpr const char* kErrorsFile = "errors.csv";
inline constexpr const char* kMatchCheckFile = "match_check.csv";
inline constexpr const char* kReportFile = "report.md";
inline constexpr const char* kTrajectoryPlotFile = "trajectory_top.png";
inline constexpr const char* kErrorByFramePlotFile = "error_by_frame.png";
inline constexpr const char* kCumulativePlotFile = "cumulative_error.png";

// Writes metrics.json, errors.csv, report.md, the three PNG plots and, with
// the estimates checked against the matches, match_check.csv into an
// existing folder; throws anchorloc::Error if a file cannot be written.
void WriteEvaluationOutputs(const std::filesystem::path& folder, const Trajectory& truth,
                            const std::vector<EstimateEvaluation>& evaluations,
                            const EvaluationOptions& options, const PlotOptions& plot_options,
                            const EvaluationInputs& inputs);

}  // namespace anchorloc
