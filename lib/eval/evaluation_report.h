// Text outputs of a trajectory evaluation: the results table (markdown, for
// stdout and docs), metrics.json, errors.csv and report.md.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eval/paired_comparison.h"
#include "eval/trajectory_evaluation.h"
#include "eval/truth_check.h"

namespace anchorloc {

// The first estimate against each other one over the frames every estimate
// measured (ComparePairedOverCommonFrames), for report.md and metrics.json.
struct PairedComparisonReport {
  PairedComparisonOptions options;
  size_t num_frames = 0;
  PairedComparisons comparisons;
};

// Where the evaluated data came from, recorded in the reports.
struct EvaluationInputs {
  std::string ground_truth_path;
  std::vector<std::string> estimate_paths;  // one per evaluation, same order
  std::string image_list_path;              // empty if not given
  std::string reference_path;               // empty if not given
  size_t num_truth_frames = 0;
  size_t num_excluded_reference_frames = 0;  // frames dropped as reference images
  std::string database_path;                 // empty if not given
  std::optional<TruthCheck> truth_check;     // the truth against database_path's matches
  // With truth_check: each estimate's poses against the same matches, in
  // the evaluations' order.
  std::vector<EstimateMatchCheck> estimate_match_checks;
  // The paired comparison of the evaluations, computed once for both reports
  // (none: no section and no metrics.json entry).
  std::optional<PairedComparisonReport> paired_comparison;
};

// Formats a count with thousands separators: 2247 -> "2,247".
std::string FormatCount(size_t count);

// Formats a value with `decimals` decimals, or "n/a" if NaN.
std::string FormatValue(double value, int decimals);

// The results table as GitHub markdown, one row per estimate: #Cameras (%),
// mean and median position error [mm], median rotation error [deg], the
// share within each threshold and the count beyond the largest. Columns are
// padded so that the raw text reads as a table too.
std::string FormatResultsTable(const std::vector<EstimateEvaluation>& evaluations,
                               const EvaluationOptions& options);

// How close the estimates lie to each other: over the frames every estimate
// measured (registered, with truth, aligned), each pair's median distance
// between their aligned camera centres, mm, and each estimate's median error
// on those frames (column "Truth"). A markdown table, one row per estimate,
// and the number of frames through `num_frames`; "" with fewer than two
// estimates, evaluations of different frame lists, or no frame in common.
std::string FormatAgreementTable(const std::vector<EstimateEvaluation>& evaluations,
                                 const EvaluationOptions& options, size_t* num_frames = nullptr);

// ComparePaired of the first estimate with each other one over the frames
// every estimate measured; nullopt where FormatAgreementTable gives "".
std::optional<PairedComparisonReport> ComparePairedOverCommonFrames(
    const std::vector<EstimateEvaluation>& evaluations,
    const PairedComparisonOptions& options = PairedComparisonOptions());

// `report` of `evaluations` as a markdown table, a row per other estimate:
// frames the first is closer on, the error ratio and its bootstrap interval,
// the share of resamples with its median at most the other's; and a row for
// at most every other's.
std::string FormatPairedComparisonTable(const std::vector<EstimateEvaluation>& evaluations,
                                        const PairedComparisonReport& report);

// Writes metrics.json: inputs, options, the truth check (if inputs hold one)
// and each estimate's alignment and summary.
void WriteMetricsJson(const std::vector<EstimateEvaluation>& evaluations,
                      const EvaluationOptions& options, const EvaluationInputs& inputs,
                      const std::filesystem::path& path);

// Writes errors.csv: one row per estimate and evaluated frame; errors empty
// when not measured.
void WriteErrorsCsv(const std::vector<EstimateEvaluation>& evaluations,
                    const std::filesystem::path& path);

// Writes match_check.csv: one row per estimate and evaluated frame it
// registered, its median pair Sampson error at the estimate's poses and at
// the true poses (inputs.estimate_match_checks; only the header without).
void WriteMatchCheckCsv(const std::vector<EstimateEvaluation>& evaluations,
                        const EvaluationInputs& inputs, const std::filesystem::path& path);

// Writes report.md: inputs, the table, alignment details, the truth check
// (if inputs hold one) and the plots
// (PNG files named in `plot_files`, relative to the report).
void WriteReportMarkdown(const std::vector<EstimateEvaluation>& evaluations,
                         const EvaluationOptions& options, const EvaluationInputs& inputs,
                         const std::vector<std::string>& plot_files,
                         const std::filesystem::path& path);

}  // namespace anchorloc
