#include "eval/evaluation_report.h"

#include <optional>

#include <gtest/gtest.h>

#include "eval/eval_test_util.h"
#include "eval/paired_comparison.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {

// Two estimates of a 10-frame truth: one exact but missing frames 8 and 9, one
// with frame 3 off by 1.5 mm and frame 4 off by 30 mm.
std::vector<EstimateEvaluation> MakeEvaluations(const EvaluationOptions& options) {
  const Trajectory truth = test::MakeHelixTrajectory(10);
  Trajectory partial;
  for (size_t i = 0; i < 8; ++i) partial.Add(test::FrameName(i), *truth.Find(test::FrameName(i)));
  Trajectory noisy;
  for (size_t i = 0; i < 10; ++i) {
    Rigid3d world_from_cam = truth.Find(test::FrameName(i))->Inverse();
    if (i == 3) world_from_cam.translation.x() += 1.5;
    if (i == 4) world_from_cam.translation.y() += 30;
    noisy.Add(test::FrameName(i), world_from_cam.Inverse());
  }
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  return {EvaluateEstimate(truth, partial, frames, options, "Partial"),
          EvaluateEstimate(truth, noisy, frames, options, "Noisy, with comma")};
}

TEST(EvaluationReport, FormatsCountsAndValues) {
  EXPECT_EQ(FormatCount(0), "0");
  EXPECT_EQ(FormatCount(999), "999");
  EXPECT_EQ(FormatCount(2247), "2,247");
  EXPECT_EQ(FormatCount(1234567), "1,234,567");
  EXPECT_EQ(FormatValue(0.4249, 2), "0.42");
  EXPECT_EQ(FormatValue(std::nan(""), 2), "n/a");
}

TEST(EvaluationReport, TableIsMarkdownWithOneRowPerEstimate) {
  const EvaluationOptions options;
  const std::string table = FormatResultsTable(MakeEvaluations(options), options);
  const std::vector<std::string> lines = StringSplit(StringTrim(table), "\n");
  ASSERT_EQ(lines.size(), 4u);  // header, alignment row, two estimates
  for (const std::string& line : lines) {
    EXPECT_TRUE(StringStartsWith(line, "| ") && StringEndsWith(line, " |")) << line;
    EXPECT_EQ(line.size(), lines[0].size()) << "columns padded to equal width";
  }
  EXPECT_NE(lines[0].find("| Method "), std::string::npos);
  EXPECT_NE(lines[0].find("<= 1 mm"), std::string::npos);
  EXPECT_NE(lines[0].find("Wrong (> 5 mm)"), std::string::npos);
  EXPECT_NE(lines[1].find("---: |"), std::string::npos);
  // Partial: 8 of 10 registered, all exact; shares over the 10 truth frames.
  const std::vector<std::string> partial = StringSplit(lines[2], "|");
  EXPECT_EQ(StringTrim(partial[1]), "Partial");
  EXPECT_EQ(StringTrim(partial[2]), "8 (80.0%)");
  EXPECT_EQ(StringTrim(partial[3]), "0.00");
  EXPECT_EQ(StringTrim(partial[6]), "80.0%");
  EXPECT_EQ(StringTrim(partial[9]), "0");
  // Noisy: mean (1.5 + 30) / 10, median 0, 8 within 1 mm, 9 within 2 and 5, one wrong.
  const std::vector<std::string> noisy = StringSplit(lines[3], "|");
  EXPECT_EQ(StringTrim(noisy[2]), "10 (100.0%)");
  EXPECT_EQ(StringTrim(noisy[3]), "3.15");
  EXPECT_EQ(StringTrim(noisy[4]), "0.00");
  EXPECT_EQ(StringTrim(noisy[6]), "80.0%");
  EXPECT_EQ(StringTrim(noisy[7]), "90.0%");
  EXPECT_EQ(StringTrim(noisy[8]), "90.0%");
  EXPECT_EQ(StringTrim(noisy[9]), "1");
}

TEST(EvaluationReport, WritesJsonCsvAndMarkdown) {
  test::TempDir dir("report");
  const EvaluationOptions options;
  const auto evaluations = MakeEvaluations(options);
  EvaluationInputs inputs;
  inputs.ground_truth_path = "gt \"model\"";
  inputs.estimate_paths = {"a", "b"};
  inputs.num_truth_frames = 10;
  inputs.paired_comparison = ComparePairedOverCommonFrames(evaluations);
  ASSERT_TRUE(inputs.paired_comparison.has_value());
  WriteMetricsJson(evaluations, options, inputs, dir / "metrics.json");
  WriteErrorsCsv(evaluations, dir / "errors.csv");
  WriteReportMarkdown(evaluations, options, inputs, {"plot.png"}, dir / "report.md");

  const std::string json = ReadFileContents(dir / "metrics.json");
  EXPECT_NE(json.find("\"ground_truth_path\": \"gt \\\"model\\\"\""), std::string::npos);
  EXPECT_NE(json.find("\"num_registered\": 8,"), std::string::npos);
  EXPECT_NE(json.find("\"mean_position_error_mm\": 3.15"), std::string::npos);
  EXPECT_NE(json.find("{\"threshold_mm\": 2, \"count\": 9, \"percent\": 90}"), std::string::npos);
  EXPECT_EQ(json.find("nan"), std::string::npos);
  // Partial against Noisy on the 8 frames both measured, as ComparePaired
  // gives it on their errors.
  std::vector<double> partial_errors, noisy_errors;
  for (size_t f = 0; f < 8; ++f) {
    partial_errors.push_back(evaluations[0].frames[f].position_error_mm);
    noisy_errors.push_back(evaluations[1].frames[f].position_error_mm);
  }
  const PairedComparisons paired = ComparePaired(partial_errors, {noisy_errors});
  EXPECT_NE(json.find("\"paired_comparison\": {\"first\": \"Partial\", \"num_frames\": 8, "
                      "\"num_resamples\": 10000, \"median_at_most_all_share\": " +
                      JsonNumber(paired.median_at_most_all_share)),
            std::string::npos)
      << json;
  EXPECT_NE(json.find(StrCat("{\"label\": \"Noisy, with comma\", \"num_first_closer\": ",
                             paired.against[0].num_first_closer, ", \"error_ratio\": ",
                             JsonNumber(paired.against[0].error_ratio), ", \"error_ratio_low\": ")),
            std::string::npos)
      << json;

  const std::vector<std::string> csv = ReadLines(dir / "errors.csv");
  ASSERT_EQ(csv.size(), 1u + 2 * 10);
  EXPECT_EQ(csv[0],
            "estimate,frame_index,image_name,has_truth,registered,alignment_inlier,"
            "position_error_mm,rotation_error_deg");
  EXPECT_EQ(csv[9], "Partial,8,frame_000008.png,1,0,0,,");
  EXPECT_TRUE(StringStartsWith(csv[15], "\"Noisy, with comma\",4,frame_000004.png,1,1,0,30"))
      << csv[15];

  const std::string md = ReadFileContents(dir / "report.md");
  EXPECT_NE(md.find(FormatResultsTable(evaluations, options)), std::string::npos);
  EXPECT_NE(md.find("## Agreement between the estimates"), std::string::npos);
  EXPECT_NE(md.find(FormatAgreementTable(evaluations, options)), std::string::npos);
  EXPECT_NE(md.find("## Paired comparison"), std::string::npos);
  EXPECT_NE(md.find(FormatPairedComparisonTable(evaluations, *inputs.paired_comparison)),
            std::string::npos);
  // Without the comparison, neither report has it.
  inputs.paired_comparison.reset();
  WriteMetricsJson(evaluations, options, inputs, dir / "metrics.json");
  WriteReportMarkdown(evaluations, options, inputs, {"plot.png"}, dir / "report.md");
  EXPECT_EQ(ReadFileContents(dir / "metrics.json").find("paired_comparison"), std::string::npos);
  EXPECT_EQ(ReadFileContents(dir / "report.md").find("## Paired comparison"), std::string::npos);
  EXPECT_NE(md.find("![plot.png](plot.png)"), std::string::npos);
}

// The truth shifted by `shift` (mm, world) at every frame but `missing`.
Trajectory Shifted(const Trajectory& truth, const Eigen::Vector3d& shift, int missing = -1) {
  Trajectory shifted;
  for (int i = 0; i < static_cast<int>(truth.Size()); ++i) {
    if (i == missing) continue;
    Rigid3d world_from_cam = truth.Find(test::FrameName(i))->Inverse();
    world_from_cam.translation += shift;
    shifted.Add(test::FrameName(i), world_from_cam.Inverse());
  }
  return shifted;
}

TEST(EvaluationReport, AgreementTableGivesTheDistancesBetweenEstimates) {
  const EvaluationOptions options;
  const Trajectory truth = test::MakeHelixTrajectory(10);
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const std::vector<EstimateEvaluation> evaluations = {
      EvaluateEstimate(truth, Shifted(truth, {2, 0, 0}), frames, options, "A"),
      EvaluateEstimate(truth, Shifted(truth, {2.5, 0, 0}), frames, options, "B"),
      EvaluateEstimate(truth, Shifted(truth, {0, -1, 0}, 9), frames, options, "C")};
  size_t num_frames = 0;
  const std::string table = FormatAgreementTable(evaluations, options, &num_frames);
  EXPECT_EQ(num_frames, 9u);  // C lacks frame 9
  const std::vector<std::string> lines = StringSplit(StringTrim(table), "\n");
  ASSERT_EQ(lines.size(), 5u) << table;
  EXPECT_EQ(lines[0], "| Estimate | Truth | A | B | C |");
  // |A - B| = 0.5, |A - C| = sqrt(5), |B - C| = sqrt(7.25) (2.69).
  EXPECT_EQ(lines[2], "| A | 2.00 | - | 0.50 | 2.24 |");
  EXPECT_EQ(lines[3], "| B | 2.50 | 0.50 | - | 2.69 |");
  EXPECT_EQ(lines[4], "| C | 1.00 | 2.24 | 2.69 | - |");
  // In metres the distances are scaled like the errors.
  EvaluationOptions metres;
  metres.mm_per_unit = 1000;
  const std::vector<EstimateEvaluation> in_metres = {
      EvaluateEstimate(truth, Shifted(truth, {0.002, 0, 0}), frames, metres, "A"),
      EvaluateEstimate(truth, Shifted(truth, {0.0025, 0, 0}), frames, metres, "B")};
  EXPECT_NE(FormatAgreementTable(in_metres, metres).find("| A | 2.00 | - | 0.50 |"),
            std::string::npos);
  // One estimate, or evaluations of different frames: no table.
  EXPECT_EQ(FormatAgreementTable({evaluations[0]}, options), "");
  const std::vector<std::string> fewer(frames.begin(), frames.begin() + 5);
  EXPECT_EQ(FormatAgreementTable(
                {evaluations[0], EvaluateEstimate(truth, truth, fewer, options, "D")}, options),
            "");
}

TEST(EvaluationReport, PairedComparisonTableComparesTheFirstEstimateWithEachOther) {
  const EvaluationOptions options;
  const Trajectory truth = test::MakeHelixTrajectory(10);
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  // A is 1 mm off everywhere, B 2 mm, C 0.5 mm (and lacks frame 9).
  const std::vector<EstimateEvaluation> evaluations = {
      EvaluateEstimate(truth, Shifted(truth, {1, 0, 0}), frames, options, "A"),
      EvaluateEstimate(truth, Shifted(truth, {0, 2, 0}), frames, options, "B"),
      EvaluateEstimate(truth, Shifted(truth, {0, 0, 0.5}, 9), frames, options, "C")};
  const std::optional<PairedComparisonReport> report = ComparePairedOverCommonFrames(evaluations);
  ASSERT_TRUE(report.has_value());
  EXPECT_EQ(report->num_frames, 9u);  // C lacks frame 9
  const std::string table = FormatPairedComparisonTable(evaluations, *report);
  const std::vector<std::string> lines = StringSplit(StringTrim(table), "\n");
  ASSERT_EQ(lines.size(), 5u) << table;
  EXPECT_EQ(lines[0],
            "| Against | Frames A is closer on | Error ratio (geometric mean) | 95% interval | "
            "Resamples with its median at most theirs |");
  // Every frame's ratio is the same, so is every resample's.
  EXPECT_EQ(lines[2], "| B | 9 of 9 | 0.500 | 0.500 to 0.500 | 100.0% |");
  EXPECT_EQ(lines[3], "| C | 0 of 9 | 2.000 | 2.000 to 2.000 | 0.0% |");
  EXPECT_EQ(lines[4], "| every other estimate | | | | 0.0% |");
  // Two estimates: no "every other" row; one: no table.
  const std::vector<EstimateEvaluation> first_two = {evaluations[0], evaluations[1]};
  const std::string two =
      FormatPairedComparisonTable(first_two, *ComparePairedOverCommonFrames(first_two));
  EXPECT_EQ(StringSplit(StringTrim(two), "\n").size(), 3u) << two;
  EXPECT_FALSE(ComparePairedOverCommonFrames({evaluations[0]}).has_value());
}

}  // namespace
}  // namespace anchorloc
