#include "eval/evaluation_report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "eval/paired_comparison.h"
#include "util/error.h"
#include "util/string.h"

namespace anchorloc {
namespace {

std::string Percent(size_t part, size_t whole) {
  if (whole == 0) return "n/a";
  return FormatValue(100.0 * static_cast<double>(part) / static_cast<double>(whole), 1) + "%";
}

std::string EscapeMarkdownCell(const std::string& text) {
  std::string escaped;
  for (const char c : text) {
    if (c == '|') escaped += '\\';
    escaped += c;
  }
  return escaped;
}

std::string CsvNumber(double value) {
  if (std::isnan(value)) return "";
  std::ostringstream stream;
  stream << std::setprecision(17) << value;
  return stream.str();
}

void WriteFile(const std::filesystem::path& path, const std::string& contents) {
  std::ofstream file(path, std::ios::binary);
  if (!file) ThrowError(path.string(), ": cannot open for writing");
  file << contents;
  file.flush();
  if (!file) ThrowError(path.string(), ": write error");
}

std::string ThresholdText(double threshold_mm) {
  std::ostringstream stream;
  stream << threshold_mm;
  return stream.str();
}

}  // namespace

std::string FormatCount(size_t count) {
  std::string digits = std::to_string(count);
  std::string grouped;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) grouped += ',';
    grouped += digits[i];
  }
  return grouped;
}

std::string FormatValue(double value, int decimals) {
  if (std::isnan(value)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

std::string FormatResultsTable(const std::vector<EstimateEvaluation>& evaluations,
                               const EvaluationOptions& options) {
  const std::string largest = ThresholdText(options.thresholds_mm.back());
  std::vector<std::string> header = {"Method", "#Cameras", "Mean error [mm]", "Median error [mm]",
                                     "Median rot. error [deg]"};
  for (const double threshold : options.thresholds_mm) {
    header.push_back("<= " + ThresholdText(threshold) + " mm");
  }
  header.push_back("Wrong (> " + largest + " mm)");

  std::vector<std::vector<std::string>> rows;
  for (const EstimateEvaluation& evaluation : evaluations) {
    const EstimateSummary& summary = evaluation.summary;
    std::vector<std::string> row = {EscapeMarkdownCell(evaluation.label),
                                    FormatCount(summary.num_registered) + " (" +
                                        Percent(summary.num_registered, summary.num_frames) + ")",
                                    FormatValue(summary.mean_position_error_mm, 2),
                                    FormatValue(summary.median_position_error_mm, 2),
                                    FormatValue(summary.median_rotation_error_deg, 2)};
    for (const size_t count : summary.num_within_threshold) {
      row.push_back(evaluation.alignment.success ? Percent(count, summary.num_with_truth) : "n/a");
    }
    row.push_back(evaluation.alignment.success ? FormatCount(summary.num_wrong) : "n/a");
    rows.push_back(std::move(row));
  }

  std::vector<size_t> widths(header.size(), 3);
  for (size_t c = 0; c < header.size(); ++c) {
    widths[c] = std::max(widths[c], header[c].size());
    for (const auto& row : rows) widths[c] = std::max(widths[c], row[c].size());
  }
  std::ostringstream table;
  // The label column is left-aligned, numbers right-aligned.
  auto write_row = [&](const std::vector<std::string>& cells) {
    table << '|';
    for (size_t c = 0; c < cells.size(); ++c) {
      table << ' ' << (c == 0 ? std::left : std::right) << std::setw(widths[c]) << cells[c] << " |";
    }
    table << '\n';
  };
  write_row(header);
  table << '|';
  for (size_t c = 0; c < header.size(); ++c) {
    table << (c == 0 ? ' ' + std::string(widths[c], '-') + " |"
                     : ' ' + std::string(widths[c] - 1, '-') + ": |");
  }
  table << '\n';
  for (const auto& row : rows) write_row(row);
  return table.str();
}

namespace {

// The indices of the frames every estimate measured; empty with fewer than
// two estimates or evaluations of different frame lists.
std::vector<size_t> FramesEveryEstimateMeasured(
    const std::vector<EstimateEvaluation>& evaluations) {
  if (evaluations.size() < 2) return {};
  const size_t num_evaluated = evaluations.front().frames.size();
  std::vector<size_t> common;
  for (size_t f = 0; f < num_evaluated; ++f) {
    bool measured = true;
    for (const EstimateEvaluation& evaluation : evaluations) {
      if (evaluation.frames.size() != num_evaluated ||
          evaluation.frames[f].name != evaluations.front().frames[f].name) {
        return {};
      }
      measured = measured && !std::isnan(evaluation.frames[f].position_error_mm);
    }
    if (measured) common.push_back(f);
  }
  return common;
}

}  // namespace

std::string FormatAgreementTable(const std::vector<EstimateEvaluation>& evaluations,
                                 const EvaluationOptions& options, size_t* num_frames) {
  if (num_frames != nullptr) *num_frames = 0;
  const std::vector<size_t> common = FramesEveryEstimateMeasured(evaluations);
  if (common.empty()) return "";
  if (num_frames != nullptr) *num_frames = common.size();
  std::ostringstream table;
  table << "| Estimate | Truth |";
  for (const EstimateEvaluation& evaluation : evaluations) {
    table << ' ' << EscapeMarkdownCell(evaluation.label) << " |";
  }
  table << "\n| --- | ---: |";
  for (size_t e = 0; e < evaluations.size(); ++e) table << " ---: |";
  table << '\n';
  for (const EstimateEvaluation& row : evaluations) {
    std::vector<double> errors;
    for (const size_t f : common) errors.push_back(row.frames[f].position_error_mm);
    table << "| " << EscapeMarkdownCell(row.label) << " | " << FormatValue(Median(errors), 2)
          << " |";
    for (const EstimateEvaluation& column : evaluations) {
      if (&column == &row) {
        table << " - |";
        continue;
      }
      std::vector<double> distances;
      for (const size_t f : common) {
        distances.push_back(
            (row.frames[f].aligned_center - column.frames[f].aligned_center).norm() *
            options.mm_per_unit);
      }
      table << ' ' << FormatValue(Median(distances), 2) << " |";
    }
    table << '\n';
  }
  return table.str();
}

std::optional<PairedComparisonReport> ComparePairedOverCommonFrames(
    const std::vector<EstimateEvaluation>& evaluations, const PairedComparisonOptions& options) {
  const std::vector<size_t> common = FramesEveryEstimateMeasured(evaluations);
  if (common.empty()) return std::nullopt;
  const auto errors_of = [&](const EstimateEvaluation& evaluation) {
    std::vector<double> errors;
    for (const size_t f : common) errors.push_back(evaluation.frames[f].position_error_mm);
    return errors;
  };
  std::vector<std::vector<double>> others;
  for (size_t e = 1; e < evaluations.size(); ++e) others.push_back(errors_of(evaluations[e]));
  return PairedComparisonReport{options, common.size(),
                                ComparePaired(errors_of(evaluations.front()), others, options)};
}

std::string FormatPairedComparisonTable(const std::vector<EstimateEvaluation>& evaluations,
                                        const PairedComparisonReport& report) {
  const PairedComparisons& result = report.comparisons;
  const std::string interval_label =
      FormatValue(100.0 * (1.0 - report.options.interval_outside_share), 0) + "% interval";
  std::ostringstream table;
  table << "| Against | Frames " << EscapeMarkdownCell(evaluations.front().label)
        << " is closer on | Error ratio (geometric mean) | " << interval_label
        << " | Resamples with its median at most theirs |\n"
        << "| --- | ---: | ---: | ---: | ---: |\n";
  for (size_t k = 0; k < result.against.size(); ++k) {
    const PairedComparison& comparison = result.against[k];
    table << "| " << EscapeMarkdownCell(evaluations[k + 1].label) << " | "
          << FormatCount(comparison.num_first_closer) << " of "
          << FormatCount(comparison.num_frames) << " | " << FormatValue(comparison.error_ratio, 3)
          << " | " << FormatValue(comparison.error_ratio_low, 3) << " to "
          << FormatValue(comparison.error_ratio_high, 3) << " | "
          << FormatValue(100.0 * comparison.median_at_most_share, 1) << "% |\n";
  }
  if (result.against.size() > 1) {
    table << "| every other estimate | | | | "
          << FormatValue(100.0 * result.median_at_most_all_share, 1) << "% |\n";
  }
  return table.str();
}

void WriteMetricsJson(const std::vector<EstimateEvaluation>& evaluations,
                      const EvaluationOptions& options, const EvaluationInputs& inputs,
                      const std::filesystem::path& path) {
  std::ostringstream json;
  json << "{\n";
  json << "  \"ground_truth_path\": " << JsonString(inputs.ground_truth_path) << ",\n";
  json << "  \"image_list_path\": " << JsonString(inputs.image_list_path) << ",\n";
  json << "  \"reference_path\": " << JsonString(inputs.reference_path) << ",\n";
  json << "  \"num_truth_frames\": " << inputs.num_truth_frames << ",\n";
  json << "  \"num_excluded_reference_frames\": " << inputs.num_excluded_reference_frames << ",\n";
  json << "  \"alignment\": " << JsonString(AlignmentTypeName(options.alignment)) << ",\n";
  json << "  \"alignment_max_error_mm\": " << JsonNumber(options.alignment_max_error_mm) << ",\n";
  json << "  \"mm_per_unit\": " << JsonNumber(options.mm_per_unit) << ",\n";
  json << "  \"thresholds_mm\": [";
  for (size_t t = 0; t < options.thresholds_mm.size(); ++t) {
    json << (t > 0 ? ", " : "") << JsonNumber(options.thresholds_mm[t]);
  }
  json << "],\n";
  if (inputs.truth_check) {
    const TruthCheck& check = *inputs.truth_check;
    json << "  \"truth_check\": {\"database_path\": " << JsonString(inputs.database_path)
         << ", \"max_error_px\": " << JsonNumber(check.max_error_px)
         << ", \"num_frames\": " << check.frames.size() << ", \"num_pairs\": " << check.num_pairs
         << ", \"median_best_pair_error_px\": " << JsonNumber(check.MedianBestPairErrorPx())
         << ", \"disagreeing_frames\": [";
    const std::vector<const FrameTruthCheck*> disagreeing = check.Disagreeing();
    for (size_t f = 0; f < disagreeing.size(); ++f) {
      json << (f > 0 ? ", " : "") << "{\"name\": " << JsonString(disagreeing[f]->name)
           << ", \"best_pair_error_px\": " << JsonNumber(disagreeing[f]->best_pair_error_px)
           << ", \"num_pairs\": " << disagreeing[f]->num_pairs << "}";
    }
    json << "]},\n";
  }
  json << "  \"estimates\": [";
  for (size_t e = 0; e < evaluations.size(); ++e) {
    const EstimateEvaluation& evaluation = evaluations[e];
    const EstimateSummary& summary = evaluation.summary;
    const AlignmentResult& alignment = evaluation.alignment;
    const Sim3d& sim3 = alignment.truth_from_estimate_world;
    json << (e > 0 ? "," : "") << "\n    {\n";
    json << "      \"label\": " << JsonString(evaluation.label) << ",\n";
    json << "      \"path\": "
         << JsonString(e < inputs.estimate_paths.size() ? inputs.estimate_paths[e] : "") << ",\n";
    json << "      \"alignment\": {\"type\": " << JsonString(AlignmentTypeName(alignment.type))
         << ", \"success\": " << (alignment.success ? "true" : "false")
         << ", \"num_common_frames\": " << alignment.num_common_frames
         << ", \"num_inliers\": " << alignment.num_inliers
         << ", \"scale\": " << JsonNumber(sim3.scale) << ", \"rotation_wxyz\": ["
         << JsonNumber(sim3.rotation.w()) << ", " << JsonNumber(sim3.rotation.x()) << ", "
         << JsonNumber(sim3.rotation.y()) << ", " << JsonNumber(sim3.rotation.z())
         << "], \"translation\": [" << JsonNumber(sim3.translation.x()) << ", "
         << JsonNumber(sim3.translation.y()) << ", " << JsonNumber(sim3.translation.z()) << "]},\n";
    json << "      \"num_frames\": " << summary.num_frames << ",\n";
    json << "      \"num_with_truth\": " << summary.num_with_truth << ",\n";
    json << "      \"num_registered\": " << summary.num_registered << ",\n";
    json << "      \"registered_percent\": "
         << JsonNumber(
                summary.num_frames == 0 ? NAN : 100.0 * summary.num_registered / summary.num_frames)
         << ",\n";
    json << "      \"num_measured\": " << summary.num_measured << ",\n";
    json << "      \"mean_position_error_mm\": " << JsonNumber(summary.mean_position_error_mm)
         << ",\n";
    json << "      \"median_position_error_mm\": " << JsonNumber(summary.median_position_error_mm)
         << ",\n";
    json << "      \"mean_rotation_error_deg\": " << JsonNumber(summary.mean_rotation_error_deg)
         << ",\n";
    json << "      \"median_rotation_error_deg\": " << JsonNumber(summary.median_rotation_error_deg)
         << ",\n";
    json << "      \"within_thresholds\": [";
    for (size_t t = 0; t < summary.num_within_threshold.size(); ++t) {
      const size_t count = summary.num_within_threshold[t];
      json << (t > 0 ? ", " : "") << "{\"threshold_mm\": " << JsonNumber(options.thresholds_mm[t])
           << ", \"count\": " << count << ", \"percent\": "
           << JsonNumber(summary.num_with_truth == 0 ? NAN : 100.0 * count / summary.num_with_truth)
           << "}";
    }
    json << "],\n";
    json << "      \"num_wrong\": " << summary.num_wrong;
    if (e < inputs.estimate_match_checks.size()) {
      const EstimateMatchCheck& match = inputs.estimate_match_checks[e];
      json << ",\n      \"match_check\": {\"num_frames\": " << match.num_frames
           << ", \"median_error_px\": " << JsonNumber(match.median_error_px)
           << ", \"truth_median_error_px\": " << JsonNumber(match.truth_median_error_px)
           << ", \"num_below_truth\": " << match.num_below_truth << "}";
    }
    json << "\n    }";
  }
  json << "\n  ]";
  if (inputs.paired_comparison) {
    const PairedComparisonReport& paired = *inputs.paired_comparison;
    json << ",\n  \"paired_comparison\": {\"first\": " << JsonString(evaluations.front().label)
         << ", \"num_frames\": " << paired.num_frames
         << ", \"num_resamples\": " << paired.options.num_resamples
         << ", \"median_at_most_all_share\": "
         << JsonNumber(paired.comparisons.median_at_most_all_share) << ", \"against\": [";
    for (size_t k = 0; k < paired.comparisons.against.size(); ++k) {
      const PairedComparison& comparison = paired.comparisons.against[k];
      json << (k > 0 ? ", " : "") << "{\"label\": " << JsonString(evaluations[k + 1].label)
           << ", \"num_first_closer\": " << comparison.num_first_closer
           << ", \"error_ratio\": " << JsonNumber(comparison.error_ratio)
           << ", \"error_ratio_low\": " << JsonNumber(comparison.error_ratio_low)
           << ", \"error_ratio_high\": " << JsonNumber(comparison.error_ratio_high)
           << ", \"median_at_most_share\": " << JsonNumber(comparison.median_at_most_share) << "}";
    }
    json << "]}";
  }
  json << "\n}\n";
  WriteFile(path, json.str());
}

void WriteErrorsCsv(const std::vector<EstimateEvaluation>& evaluations,
                    const std::filesystem::path& path) {
  std::ostringstream csv;
  csv << "estimate,frame_index,image_name,has_truth,registered,alignment_inlier,"
         "position_error_mm,rotation_error_deg\n";
  for (const EstimateEvaluation& evaluation : evaluations) {
    for (const FrameEvaluation& frame : evaluation.frames) {
      csv << CsvField(evaluation.label) << ',' << frame.frame_index << ',' << CsvField(frame.name)
          << ',' << int(frame.has_truth) << ',' << int(frame.registered) << ','
          << int(frame.alignment_inlier) << ',' << CsvNumber(frame.position_error_mm) << ','
          << CsvNumber(frame.rotation_error_deg) << '\n';
    }
  }
  WriteFile(path, csv.str());
}

void WriteMatchCheckCsv(const std::vector<EstimateEvaluation>& evaluations,
                        const EvaluationInputs& inputs, const std::filesystem::path& path) {
  std::ostringstream csv;
  csv << "estimate,image_name,median_pair_error_px,truth_median_pair_error_px\n";
  for (size_t e = 0; e < inputs.estimate_match_checks.size() && e < evaluations.size(); ++e) {
    for (const FrameMatchCheck& frame : inputs.estimate_match_checks[e].frames) {
      csv << CsvField(evaluations[e].label) << ',' << CsvField(frame.name) << ','
          << CsvNumber(frame.error_px) << ',' << CsvNumber(frame.truth_error_px) << '\n';
    }
  }
  WriteFile(path, csv.str());
}

void WriteReportMarkdown(const std::vector<EstimateEvaluation>& evaluations,
                         const EvaluationOptions& options, const EvaluationInputs& inputs,
                         const std::vector<std::string>& plot_files,
                         const std::filesystem::path& path) {
  const size_t num_frames = evaluations.empty() ? 0 : evaluations.front().summary.num_frames;
  const size_t num_with_truth =
      evaluations.empty() ? 0 : evaluations.front().summary.num_with_truth;
  std::ostringstream md;
  md << "# Trajectory evaluation\n\n";
  md << "- Ground truth: `" << inputs.ground_truth_path << "` ("
     << FormatCount(inputs.num_truth_frames) << " frames)\n";
  if (!inputs.reference_path.empty()) {
    md << "- Reference model: `" << inputs.reference_path << "` ("
       << FormatCount(inputs.num_excluded_reference_frames)
       << " of its images excluded from the evaluation)\n";
  }
  md << "- Evaluated frames: " << FormatCount(num_frames)
     << (inputs.image_list_path.empty() ? " (every truth frame"
                                        : " (listed in `" + inputs.image_list_path + "`")
     << (inputs.reference_path.empty() ? ")" : ", minus reference images)") << "; "
     << FormatCount(num_with_truth) << " with truth\n";
  md << "- Alignment: " << AlignmentTypeName(options.alignment);
  if (options.alignment != AlignmentType::kNone) {
    md << " (Umeyama in RANSAC on camera centres, inlier threshold "
       << ThresholdText(options.alignment_max_error_mm) << " mm)";
  }
  md << "\n- Units: " << ThresholdText(options.mm_per_unit) << " mm per model unit\n\n";
  md << "## Results\n\n" << FormatResultsTable(evaluations, options) << "\n";
  md << "**#Cameras**: evaluated frames the estimate holds (percentage of the evaluated "
        "frames). **Errors**: over registered frames with truth; position error is the "
        "distance between camera centres, rotation error the angle of R_est^T R_gt. "
        "**Threshold columns**: share of the evaluated frames with truth within the "
        "threshold (unregistered frames count as failures). **Wrong**: registered frames "
        "beyond the largest threshold.\n\n";
  md << "## Alignment\n\n| Estimate | Type | Aligned | Common frames | Inliers | Scale |\n"
     << "| --- | --- | --- | ---: | ---: | ---: |\n";
  for (const EstimateEvaluation& evaluation : evaluations) {
    const AlignmentResult& alignment = evaluation.alignment;
    md << "| " << EscapeMarkdownCell(evaluation.label) << " | " << AlignmentTypeName(alignment.type)
       << " | " << (alignment.success ? "yes" : "no") << " | "
       << FormatCount(alignment.num_common_frames) << " | " << FormatCount(alignment.num_inliers)
       << " | " << FormatValue(alignment.truth_from_estimate_world.scale, 6) << " |\n";
  }
  size_t num_agreement_frames = 0;
  const std::string agreement = FormatAgreementTable(evaluations, options, &num_agreement_frames);
  if (!agreement.empty()) {
    md << "\n## Agreement between the estimates\n\n"
       << "Median distance between the camera centres of two estimates, mm, over the "
       << FormatCount(num_agreement_frames) << (num_agreement_frames == 1 ? " frame" : " frames")
       << " every estimate measured; Truth: each estimate's median error on them. "
          "Estimates that lie much closer to each other than to the truth share most of the "
          "error measured against it.\n\n"
       << agreement;
  }
  if (inputs.paired_comparison) {
    const PairedComparisonReport& paired = *inputs.paired_comparison;
    md << "\n## Paired comparison\n\n"
       << EscapeMarkdownCell(evaluations.front().label) << " against each other estimate over the "
       << FormatCount(paired.num_frames) << (paired.num_frames == 1 ? " frame" : " frames")
       << " every estimate measured: on how many its position error is the smaller, the "
          "geometric mean of the frames' error ratios (below 1: closer), and, over "
       << FormatCount(static_cast<size_t>(paired.options.num_resamples))
       << " bootstrap resamples of those frames (fixed seed), the ratio's interval and how "
          "often its median error is at most the other's. A median over few frames moves "
          "with the frames drawn: a share well away from both 0% and 100% says the medians' "
          "order is not settled by these frames.\n\n"
       << FormatPairedComparisonTable(evaluations, paired);
  }
  if (inputs.truth_check) {
    const TruthCheck& check = *inputs.truth_check;
    const std::vector<const FrameTruthCheck*> disagreeing = check.Disagreeing();
    md << "\n## Ground truth against the matches\n\n"
       << "- Database: `" << inputs.database_path << "`; " << FormatCount(check.frames.size())
       << " truth frames in " << FormatCount(check.num_pairs)
       << " verified pairs; median over frames of the best pair's median Sampson error "
       << FormatValue(check.MedianBestPairErrorPx(), 2) << " px\n"
       << "- " << FormatCount(disagreeing.size())
       << (disagreeing.size() == 1 ? " frame disagrees with its" : " frames disagree with their")
       << " images (even the best pair above " << ThresholdText(check.max_error_px) << " px)"
       << (disagreeing.empty() ? "" : ": errors against their truth are not the estimates' own")
       << ".\n";
    if (!inputs.estimate_match_checks.empty()) {
      md << "\nEach estimate's poses against the same matches (every frame it holds at its "
            "pose there, its reference images too; the frames it lacks at their true "
            "poses), over the evaluated frames it registered. A frame the images explain "
            "better at the estimated pose than at the true one has part of its measured "
            "error in the truth.\n\n"
         << "| Estimate | Frames | Median pair error at its poses [px] | At the true poses "
            "[px] | Frames explained better than by the truth |\n"
         << "| --- | ---: | ---: | ---: | ---: |\n";
      for (size_t e = 0; e < inputs.estimate_match_checks.size() && e < evaluations.size(); ++e) {
        const EstimateMatchCheck& match = inputs.estimate_match_checks[e];
        md << "| " << EscapeMarkdownCell(evaluations[e].label) << " | "
           << FormatCount(match.num_frames) << " | " << FormatValue(match.median_error_px, 3)
           << " | " << FormatValue(match.truth_median_error_px, 3) << " | "
           << FormatCount(match.num_below_truth) << " |\n";
      }
    }
    if (!disagreeing.empty()) {
      md << "\n| Frame | Best pair error [px] | Best partner | Median pair error [px] | Pairs |\n"
         << "| --- | ---: | --- | ---: | ---: |\n";
      for (const FrameTruthCheck* frame : disagreeing) {
        md << "| " << EscapeMarkdownCell(frame->name) << " | "
           << FormatValue(frame->best_pair_error_px, 2) << " | "
           << EscapeMarkdownCell(frame->best_partner) << " | "
           << FormatValue(frame->median_pair_error_px, 2) << " | " << frame->num_pairs << " |\n";
      }
    }
  }
  md << "\n## Plots\n\n";
  for (const std::string& file : plot_files) md << "![" << file << "](" << file << ")\n\n";
  WriteFile(path, md.str());
}

}  // namespace anchorloc
