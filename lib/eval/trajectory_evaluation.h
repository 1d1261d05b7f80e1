// Accuracy of estimated camera trajectories against a ground truth, frames
// paired by image name: registration rate, camera-centre error (mm), rotation
// error (degrees) and the share of frames within error thresholds, as in
// Table 1 of Taira et al., "Video-Based Camera Localization Using Anchor View
// Detection and Recursive 3D Reconstruction".
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "eval/trajectory.h"
#include "geometry/sim3.h"

namespace anchorloc {

// How an estimate is brought into the truth's world frame before measuring.
enum class AlignmentType {
  kNone,  // both already share a frame (e.g. registered to the same model)
  kSe3,   // rotation and translation fitted on the common camera centres
  kSim3,  // rotation, translation and scale fitted on the common camera centres
};

// "none", "se3", "sim3"; ParseAlignmentType throws anchorloc::Error on other text.
AlignmentType ParseAlignmentType(const std::string& text);
std::string AlignmentTypeName(AlignmentType type);

// What is measured and how estimates are aligned.
struct EvaluationOptions {
  // Position-error thresholds in mm, strictly ascending and positive. The
  // share of frames within each is reported; registered frames beyond the
  // largest count as "wrong".
  std::vector<double> thresholds_mm = {1.0, 2.0, 5.0};

  // Millimetres per model unit: 1 if the models are in mm, 1000 if in metres.
  double mm_per_unit = 1.0;

  // How each estimate is aligned to the truth.
  AlignmentType alignment = AlignmentType::kNone;

  // se3/sim3: RANSAC inlier threshold on the camera-centre distance after
  // alignment, in mm. Outliers are still evaluated, only not fitted.
  double alignment_max_error_mm = 5.0;

  // se3/sim3: fewest common frames (registered, with truth) to align; with
  // fewer the estimate is reported as not aligned. At least 3.
  int alignment_min_num_frames = 3;

  // se3/sim3: RANSAC trial bound and confidence (as in COLMAP's RANSACOptions).
  int alignment_max_num_trials = 10000;
  double alignment_confidence = 0.9999;

  // Seed of the RANSAC sampler (fixed, so reports are reproducible).
  uint64_t random_seed = 0;

  bool Check() const;
};

// The result for one evaluated frame of one estimate.
struct FrameEvaluation {
  std::string name;
  size_t frame_index = 0;         // position in the evaluated frame list
  bool has_truth = false;         // the truth holds this frame
  bool registered = false;        // the estimate holds this frame
  bool alignment_inlier = false;  // used by the final se3/sim3 fit
  // Set when registered, with truth and the alignment succeeded; else NaN.
  double position_error_mm = std::numeric_limits<double>::quiet_NaN();
  double rotation_error_deg = std::numeric_limits<double>::quiet_NaN();
  // Aligned pose (cam_from_world in the truth's world frame and units) and
  // its camera centre; valid when registered and aligned.
  Rigid3d aligned_cam_from_world;
  Eigen::Vector3d aligned_center = Eigen::Vector3d::Zero();
};

// The transform applied to an estimate.
struct AlignmentResult {
  AlignmentType type = AlignmentType::kNone;
  bool success = false;
  Sim3d truth_from_estimate_world;  // identity for kNone
  size_t num_common_frames = 0;     // registered frames with truth
  size_t num_inliers = 0;           // common frames within alignment_max_error_mm
};

// Aggregates over the evaluated frames of one estimate.
struct EstimateSummary {
  size_t num_frames = 0;      // evaluated frames
  size_t num_with_truth = 0;  // evaluated frames the truth holds
  size_t num_registered = 0;  // evaluated frames the estimate holds
  size_t num_measured = 0;    // registered, with truth and aligned
  // Over measured frames; NaN if none.
  double mean_position_error_mm = std::numeric_limits<double>::quiet_NaN();
  double median_position_error_mm = std::numeric_limits<double>::quiet_NaN();
  double mean_rotation_error_deg = std::numeric_limits<double>::quiet_NaN();
  double median_rotation_error_deg = std::numeric_limits<double>::quiet_NaN();
  // Per threshold: measured frames with position error <= threshold.
  std::vector<size_t> num_within_threshold;
  // Measured frames with position error > the largest threshold.
  size_t num_wrong = 0;
};

// Everything measured for one estimate.
struct EstimateEvaluation {
  std::string label;
  AlignmentResult alignment;
  std::vector<FrameEvaluation> frames;
  EstimateSummary summary;
};

// Orders names as text, except that runs of digits compare by value
// ("frame_9" < "frame_10").
bool NaturalNameLess(const std::string& a, const std::string& b);

// The frames to evaluate: `image_list` in its order if non-empty, else every
// truth frame in natural name order; in both cases without the names in
// `excluded` (the reference model's images). Throws on duplicate list names.
std::vector<std::string> SelectEvaluationFrames(const Trajectory& truth,
                                                const std::vector<std::string>& image_list,
                                                const std::unordered_set<std::string>& excluded);

// The median (the mean of the two middle values for an even count); NaN if
// `values` is empty.
double Median(std::vector<double> values);

// Angle in degrees of R_a^T R_b for two cam_from_world rotations.
double RotationErrorDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// Aligns `estimate` to `truth` as options say and measures every frame.
// @param frames the evaluated frame names (SelectEvaluationFrames).
// @return per-frame errors, the alignment used and the summary.
EstimateEvaluation EvaluateEstimate(const Trajectory& truth, const Trajectory& estimate,
                                    const std::vector<std::string>& frames,
                                    const EvaluationOptions& options, const std::string& label);

// A hint for an estimate evaluated without alignment that is plainly in
// another world frame than the truth (a mapper model has its own): its median
// position error is beyond the largest threshold and a sim3 alignment on the
// same frames cuts it to under a tenth. Empty otherwise, and for an
// evaluation with alignment.
std::string FrameMismatchHint(const Trajectory& truth, const Trajectory& estimate,
                              const std::vector<std::string>& frames,
                              const EvaluationOptions& options,
                              const EstimateEvaluation& evaluation);

// Recomputes the summary of already measured frames.
EstimateSummary SummarizeFrames(const std::vector<FrameEvaluation>& frames,
                                const EvaluationOptions& options);

}  // namespace anchorloc
