#include "eval/trajectory_evaluation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numeric>

#include <glog/logging.h>

#include "eval/trajectory_alignment.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + middle, values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + middle);
  return 0.5 * (lower + upper);
}

namespace {

double Mean(const std::vector<double>& values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

bool IsDigit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

}  // namespace

AlignmentType ParseAlignmentType(const std::string& text) {
  if (text == "none") return AlignmentType::kNone;
  if (text == "se3") return AlignmentType::kSe3;
  if (text == "sim3") return AlignmentType::kSim3;
  ThrowError("alignment '", text, "' is not one of none, se3, sim3");
}

std::string AlignmentTypeName(AlignmentType type) {
  switch (type) {
    case AlignmentType::kNone: return "none";
    case AlignmentType::kSe3: return "se3";
    case AlignmentType::kSim3: return "sim3";
  }
  return "unknown";
}

bool EvaluationOptions::Check() const {
  CHECK_OPTION(!thresholds_mm.empty(), thresholds_mm, "hold at least one threshold");
  for (size_t i = 0; i < thresholds_mm.size(); ++i) {
    CHECK_OPTION(thresholds_mm[i] > 0 && std::isfinite(thresholds_mm[i]), thresholds_mm[i],
                 "be > 0 and finite at i = " + std::to_string(i));
    CHECK_OPTION(i == 0 || thresholds_mm[i] > thresholds_mm[i - 1], thresholds_mm[i],
                 "be > thresholds_mm[i - 1] (increasing) at i = " + std::to_string(i));
  }
  CHECK_OPTION_GT(mm_per_unit, 0);
  CHECK_OPTION_FINITE(mm_per_unit);
  CHECK_OPTION_GT(alignment_max_error_mm, 0);
  CHECK_OPTION_GE(alignment_min_num_frames, 3);
  CHECK_OPTION_GT(alignment_max_num_trials, 0);
  CHECK_OPTION_GT(alignment_confidence, 0);
  CHECK_OPTION_LT(alignment_confidence, 1);
  return true;
}

bool NaturalNameLess(const std::string& a, const std::string& b) {
  size_t i = 0;
  size_t j = 0;
  while (i < a.size() && j < b.size()) {
    if (IsDigit(a[i]) && IsDigit(b[j])) {
      size_t end_a = i;
      size_t end_b = j;
      while (end_a < a.size() && IsDigit(a[end_a])) ++end_a;
      while (end_b < b.size() && IsDigit(b[end_b])) ++end_b;
      // Compare the runs by value without overflow: strip leading zeros, then
      // a longer run is larger, equal lengths compare as text.
      size_t start_a = i;
      size_t start_b = j;
      while (start_a + 1 < end_a && a[start_a] == '0') ++start_a;
      while (start_b + 1 < end_b && b[start_b] == '0') ++start_b;
      const size_t length_a = end_a - start_a;
      const size_t length_b = end_b - start_b;
      if (length_a != length_b) return length_a < length_b;
      const int order = a.compare(start_a, length_a, b, start_b, length_b);
      if (order != 0) return order < 0;
      i = end_a;
      j = end_b;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return (a.size() - i) < (b.size() - j);
  return a < b;  // equal up to leading zeros: fall back to plain text order
}

std::vector<std::string> SelectEvaluationFrames(const Trajectory& truth,
                                                const std::vector<std::string>& image_list,
                                                const std::unordered_set<std::string>& excluded) {
  std::vector<std::string> frames;
  if (!image_list.empty()) {
    std::unordered_set<std::string> seen;
    for (const std::string& name : image_list) {
      if (!seen.insert(name).second) {
        ThrowError("image list: frame '", name, "' appears twice");
      }
      if (excluded.count(name) == 0) frames.push_back(name);
    }
  } else {
    for (const std::string& name : truth.Names()) {
      if (excluded.count(name) == 0) frames.push_back(name);
    }
    std::sort(frames.begin(), frames.end(), NaturalNameLess);
  }
  return frames;
}

double RotationErrorDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond relative = a.conjugate() * b;
  // atan2 of the vector and scalar parts is accurate for tiny and large angles.
  const double angle_rad = 2.0 * std::atan2(relative.vec().norm(), std::abs(relative.w()));
  return angle_rad * 180.0 / M_PI;
}

EstimateSummary SummarizeFrames(const std::vector<FrameEvaluation>& frames,
                                const EvaluationOptions& options) {
  EstimateSummary summary;
  summary.num_frames = frames.size();
  summary.num_within_threshold.assign(options.thresholds_mm.size(), 0);
  std::vector<double> position_errors;
  std::vector<double> rotation_errors;
  for (const FrameEvaluation& frame : frames) {
    if (frame.has_truth) ++summary.num_with_truth;
    if (frame.registered) ++summary.num_registered;
    if (std::isnan(frame.position_error_mm)) continue;
    position_errors.push_back(frame.position_error_mm);
    rotation_errors.push_back(frame.rotation_error_deg);
    for (size_t t = 0; t < options.thresholds_mm.size(); ++t) {
      if (frame.position_error_mm <= options.thresholds_mm[t]) {
        ++summary.num_within_threshold[t];
      }
    }
    if (frame.position_error_mm > options.thresholds_mm.back()) ++summary.num_wrong;
  }
  summary.num_measured = position_errors.size();
  summary.mean_position_error_mm = Mean(position_errors);
  summary.median_position_error_mm = Median(position_errors);
  summary.mean_rotation_error_deg = Mean(rotation_errors);
  summary.median_rotation_error_deg = Median(rotation_errors);
  return summary;
}

EstimateEvaluation EvaluateEstimate(const Trajectory& truth, const Trajectory& estimate,
                                    const std::vector<std::string>& frames,
                                    const EvaluationOptions& options, const std::string& label) {
  CHECK(options.Check());
  EstimateEvaluation evaluation;
  evaluation.label = label;
  evaluation.frames.resize(frames.size());

  // Camera centres of the common frames, the input of the alignment.
  std::vector<size_t> common;
  std::vector<Eigen::Vector3d> estimate_centers;
  std::vector<Eigen::Vector3d> truth_centers;
  for (size_t i = 0; i < frames.size(); ++i) {
    FrameEvaluation& frame = evaluation.frames[i];
    frame.name = frames[i];
    frame.frame_index = i;
    const Rigid3d* truth_pose = truth.Find(frame.name);
    const Rigid3d* estimate_pose = estimate.Find(frame.name);
    frame.has_truth = truth_pose != nullptr;
    frame.registered = estimate_pose != nullptr;
    if (frame.has_truth && frame.registered) {
      common.push_back(i);
      estimate_centers.push_back(ProjectionCenter(*estimate_pose));
      truth_centers.push_back(ProjectionCenter(*truth_pose));
    }
  }

  std::vector<char> inlier_mask;
  evaluation.alignment = AlignCameraCenters(estimate_centers, truth_centers, options, &inlier_mask);
  if (!evaluation.alignment.success) {
    LOG(WARNING) << label << ": " << AlignmentTypeName(options.alignment) << " alignment failed on "
                 << common.size() << " common frames; no errors measured";
  }
  for (size_t k = 0; k < common.size(); ++k) {
    evaluation.frames[common[k]].alignment_inlier =
        options.alignment != AlignmentType::kNone && inlier_mask[k] != 0;
  }

  if (evaluation.alignment.success) {
    const Sim3d& truth_from_estimate = evaluation.alignment.truth_from_estimate_world;
    for (FrameEvaluation& frame : evaluation.frames) {
      if (!frame.registered) continue;
      const Rigid3d aligned =
          TransformCamFromWorld(truth_from_estimate, *estimate.Find(frame.name));
      frame.aligned_cam_from_world = aligned;
      frame.aligned_center = ProjectionCenter(aligned);
      if (!frame.has_truth) continue;
      const Rigid3d& truth_pose = *truth.Find(frame.name);
      frame.position_error_mm =
          (frame.aligned_center - ProjectionCenter(truth_pose)).norm() * options.mm_per_unit;
      frame.rotation_error_deg = RotationErrorDeg(aligned.rotation, truth_pose.rotation);
    }
  }
  evaluation.summary = SummarizeFrames(evaluation.frames, options);
  return evaluation;
}

std::string FrameMismatchHint(const Trajectory& truth, const Trajectory& estimate,
                              const std::vector<std::string>& frames,
                              const EvaluationOptions& options,
                              const EstimateEvaluation& evaluation) {
  if (options.alignment != AlignmentType::kNone) return "";
  const double unaligned = evaluation.summary.median_position_error_mm;
  if (!(unaligned > options.thresholds_mm.back())) return "";
  EvaluationOptions sim3 = options;
  sim3.alignment = AlignmentType::kSim3;
  // The inlier bound scales with the error the frames have as they are.
  sim3.alignment_max_error_mm = std::max(options.alignment_max_error_mm, 0.05 * unaligned);
  const EstimateEvaluation aligned = EvaluateEstimate(truth, estimate, frames, sim3, "sim3");
  const double aligned_median = aligned.summary.median_position_error_mm;
  if (!aligned.alignment.success || !(aligned_median < 0.1 * unaligned)) return "";
  return StrCat("median position error ", unaligned, " mm without alignment, ", aligned_median,
                " mm after a sim3 alignment (scale ",
                aligned.alignment.truth_from_estimate_world.scale,
                "): the estimate looks like it is in another world frame than the truth; "
                "evaluate with --alignment sim3");
}

}  // namespace anchorloc
