#include "eval/evaluation_outputs.h"

namespace anchorloc {

void WriteEvaluationOutputs(const std::filesystem::path& folder, const Trajectory& truth,
                            const std::vector<EstimateEvaluation>& evaluations,
                            const EvaluationOptions& options, const PlotOptions& plot_options,
                            const EvaluationInputs& inputs) {
  WriteMetricsJson(evaluations, options, inputs, folder / kMetricsFile);
  WriteErrorsCsv(evaluations, folder / kErrorsFile);
  if (!inputs.estimate_match_checks.empty()) {
    WriteMatchCheckCsv(evaluations, inputs, folder / kMatchCheckFile);
  }
  WriteTrajectoryPlot(truth, evaluations, options, plot_options, folder / kTrajectoryPlotFile);
  WriteErrorByFramePlot(evaluations, options, folder / kErrorByFramePlotFile);
  WriteCumulativeErrorPlot(evaluations, options, folder / kCumulativePlotFile);
  WriteReportMarkdown(evaluations, options, inputs,
                      {kTrajectoryPlotFile, kErrorByFramePlotFile, kCumulativePlotFile},
                      folder / kReportFile);
}

}  // namespace anchorloc
