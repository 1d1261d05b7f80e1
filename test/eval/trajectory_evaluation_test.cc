#include "eval/trajectory_evaluation.h"

#include <gtest/gtest.h>

#include "eval/eval_test_util.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Errors of exact copies come only from rounding in the centre and rotation
// computations on coordinates of order 100 mm.
constexpr double kExactTolerance = 1e-9;

// The truth with frame `name` moved by `offset` (world units) and rotated by
// `angle_deg` about the camera's x axis.
Trajectory Perturb(const Trajectory& truth, const std::string& name, const Eigen::Vector3d& offset,
                   double angle_deg) {
  Trajectory perturbed;
  for (const std::string& frame : truth.Names()) {
    Rigid3d world_from_cam = truth.Find(frame)->Inverse();
    if (frame == name) {
      world_from_cam.translation += offset;
      world_from_cam.rotation =
          world_from_cam.rotation *
          Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * M_PI / 180, Eigen::Vector3d::UnitX()));
    }
    perturbed.Add(frame, world_from_cam.Inverse());
  }
  return perturbed;
}

TEST(Evaluation, IdenticalTrajectoryHasZeroError) {
  const Trajectory truth = test::MakeHelixTrajectory(40);
  const EvaluationOptions options;
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const EstimateEvaluation evaluation = EvaluateEstimate(truth, truth, frames, options, "same");
  EXPECT_EQ(evaluation.summary.num_frames, 40u);
  EXPECT_EQ(evaluation.summary.num_registered, 40u);
  EXPECT_EQ(evaluation.summary.num_measured, 40u);
  EXPECT_LT(evaluation.summary.mean_position_error_mm, kExactTolerance);
  EXPECT_LT(evaluation.summary.median_rotation_error_deg, kExactTolerance);
  EXPECT_EQ(evaluation.summary.num_within_threshold, std::vector<size_t>({40, 40, 40}));
  EXPECT_EQ(evaluation.summary.num_wrong, 0u);
}

TEST(Evaluation, KnownPerturbationsGiveKnownErrors) {
  const Trajectory truth = test::MakeHelixTrajectory(10);
  Trajectory estimate = Perturb(truth, test::FrameName(2), {0, 1.5, 0}, 0);
  estimate = Perturb(estimate, test::FrameName(5), {2.4, 0, 3.2}, 2.5);  // 4 mm
  estimate = Perturb(estimate, test::FrameName(7), {0, 0, -20}, 0);      // wrong
  EvaluationOptions options;
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const EstimateEvaluation evaluation = EvaluateEstimate(truth, estimate, frames, options, "p");
  EXPECT_NEAR(evaluation.frames[2].position_error_mm, 1.5, kExactTolerance);
  EXPECT_NEAR(evaluation.frames[5].position_error_mm, 4.0, kExactTolerance);
  EXPECT_NEAR(evaluation.frames[5].rotation_error_deg, 2.5, kExactTolerance);
  EXPECT_NEAR(evaluation.frames[7].position_error_mm, 20.0, kExactTolerance);
  const EstimateSummary& summary = evaluation.summary;
  EXPECT_NEAR(summary.mean_position_error_mm, (1.5 + 4 + 20) / 10, kExactTolerance);
  EXPECT_NEAR(summary.median_position_error_mm, 0.0, kExactTolerance);
  EXPECT_NEAR(summary.median_rotation_error_deg, 0.0, kExactTolerance);
  EXPECT_NEAR(summary.mean_rotation_error_deg, 0.25, kExactTolerance);
  // <= 1: seven exact frames; <= 2: plus 1.5; <= 5: plus the 4 mm frame.
  EXPECT_EQ(summary.num_within_threshold, std::vector<size_t>({7, 8, 9}));
  EXPECT_EQ(summary.num_wrong, 1u);

  // Millimetres per unit scale the position errors, not the rotations.
  options.mm_per_unit = 1000;
  const EstimateEvaluation in_metres = EvaluateEstimate(truth, estimate, frames, options, "m");
  EXPECT_NEAR(in_metres.frames[2].position_error_mm, 1500, 1e-6);
  EXPECT_NEAR(in_metres.frames[5].rotation_error_deg, 2.5, kExactTolerance);
}

TEST(Evaluation, MissingAndRenamedFramesCountAsNotRegistered) {
  const Trajectory truth = test::MakeHelixTrajectory(10);
  Trajectory estimate;
  for (size_t i = 0; i < 10; ++i) {
    if (i == 3 || i == 4) continue;  // missing
    const std::string name = i == 6 ? "renamed_" + test::FrameName(6) : test::FrameName(i);
    estimate.Add(name, *truth.Find(test::FrameName(i)));
  }
  estimate.Add("extra_frame.png", Rigid3d());  // not evaluated: not a truth frame
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const EstimateEvaluation evaluation =
      EvaluateEstimate(truth, estimate, frames, EvaluationOptions(), "e");
  EXPECT_EQ(evaluation.summary.num_frames, 10u);
  EXPECT_EQ(evaluation.summary.num_registered, 7u);
  EXPECT_EQ(evaluation.summary.num_measured, 7u);
  EXPECT_FALSE(evaluation.frames[3].registered);
  EXPECT_FALSE(evaluation.frames[4].registered);
  EXPECT_FALSE(evaluation.frames[6].registered);
  EXPECT_TRUE(std::isnan(evaluation.frames[6].position_error_mm));
  // Unregistered frames are failures in the threshold shares.
  EXPECT_EQ(evaluation.summary.num_within_threshold[2], 7u);
  EXPECT_LT(evaluation.summary.mean_position_error_mm, kExactTolerance);
}

TEST(Evaluation, ImageListFramesWithoutTruthCountInTheDenominatorOnly) {
  const Trajectory truth = test::MakeHelixTrajectory(5);
  Trajectory estimate = truth;
  estimate.Add("no_truth.png", Rigid3d());
  const std::vector<std::string> list = {test::FrameName(4), "no_truth.png", test::FrameName(0),
                                         "neither.png"};
  const auto frames = SelectEvaluationFrames(truth, list, {});
  EXPECT_EQ(frames, list);  // list order kept
  const EstimateEvaluation evaluation =
      EvaluateEstimate(truth, estimate, frames, EvaluationOptions(), "e");
  EXPECT_EQ(evaluation.summary.num_frames, 4u);
  EXPECT_EQ(evaluation.summary.num_with_truth, 2u);
  EXPECT_EQ(evaluation.summary.num_registered, 3u);
  EXPECT_EQ(evaluation.summary.num_measured, 2u);
  EXPECT_EQ(evaluation.frames[1].name, "no_truth.png");
  EXPECT_TRUE(evaluation.frames[1].registered);
  EXPECT_FALSE(evaluation.frames[1].has_truth);
  EXPECT_THROW(SelectEvaluationFrames(truth, {"a", "b", "a"}, {}), Error);
}

TEST(Evaluation, ReferenceImagesAreExcluded) {
  const Trajectory truth = test::MakeHelixTrajectory(6);
  const std::unordered_set<std::string> reference = {test::FrameName(1), test::FrameName(4),
                                                     "db_0001.png"};
  const auto frames = SelectEvaluationFrames(truth, {}, reference);
  EXPECT_EQ(frames, std::vector<std::string>({test::FrameName(0), test::FrameName(2),
                                              test::FrameName(3), test::FrameName(5)}));
  const auto listed =
      SelectEvaluationFrames(truth, {test::FrameName(1), test::FrameName(2)}, reference);
  EXPECT_EQ(listed, std::vector<std::string>({test::FrameName(2)}));
}

TEST(Evaluation, TruthFramesAreInNaturalNameOrder) {
  Trajectory truth;
  for (const std::string name : {"f10.png", "f9.png", "f100.png", "e.png", "f09.png"}) {
    truth.Add(name, Rigid3d());
  }
  EXPECT_EQ(SelectEvaluationFrames(truth, {}, {}),
            std::vector<std::string>({"e.png", "f09.png", "f9.png", "f10.png", "f100.png"}));
  EXPECT_TRUE(NaturalNameLess("a2b", "a10b"));
  EXPECT_FALSE(NaturalNameLess("a10b", "a2b"));
  EXPECT_FALSE(NaturalNameLess("x", "x"));
  EXPECT_TRUE(NaturalNameLess("x", "x1"));
  // Digit runs longer than any integer type still compare by value.
  EXPECT_TRUE(NaturalNameLess("n99999999999999999999999", "n100000000000000000000000"));
}

TEST(Evaluation, RotationErrorIsAccurateForTinyAndLargeAngles) {
  const Eigen::Quaterniond a = Eigen::Quaterniond(0.3, -0.2, 0.9, 0.1).normalized();
  for (const double angle_deg : {1e-7, 0.5, 90.0, 179.0}) {
    const Eigen::Quaterniond b =
        a * Eigen::Quaterniond(
                Eigen::AngleAxisd(angle_deg * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized()));
    // Relative 1e-6 covers the tiny angle, where acos-based formulas lose everything.
    EXPECT_NEAR(RotationErrorDeg(a, b), angle_deg, 1e-6 * angle_deg + 1e-12) << angle_deg;
    // The sign of a quaternion does not matter.
    EXPECT_NEAR(RotationErrorDeg(a, Eigen::Quaterniond(-b.coeffs())), angle_deg,
                1e-6 * angle_deg + 1e-12);
  }
}

TEST(Evaluation, OptionsCheck) {
  EvaluationOptions options;
  EXPECT_TRUE(options.Check());
  options.thresholds_mm = {1, 1};
  EXPECT_FALSE(options.Check());
  options.thresholds_mm = {};
  EXPECT_FALSE(options.Check());
  options = EvaluationOptions();
  options.mm_per_unit = 0;
  EXPECT_FALSE(options.Check());
  options = EvaluationOptions();
  options.alignment_min_num_frames = 2;
  EXPECT_FALSE(options.Check());
  EXPECT_EQ(ParseAlignmentType("sim3"), AlignmentType::kSim3);
  EXPECT_EQ(AlignmentTypeName(ParseAlignmentType("se3")), "se3");
  EXPECT_THROW(ParseAlignmentType("affine"), Error);
}

// A mapper model is in its own world frame: without alignment its errors
// are those of the frames' offset, which a hint points out; an estimate in
// the truth's frame (or evaluated with alignment) gets no hint.
TEST(Evaluation, EstimateInAnotherWorldFrameGetsAHint) {
  const Trajectory truth = test::MakeHelixTrajectory(30);
  const Trajectory other_frame = test::TransformTrajectory(
      truth, 0.01, Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(3.0, -1.0, 2.0));
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  EvaluationOptions options;
  const EstimateEvaluation far = EvaluateEstimate(truth, other_frame, frames, options, "far");
  const std::string hint = FrameMismatchHint(truth, other_frame, frames, options, far);
  EXPECT_NE(hint.find("another world frame"), std::string::npos) << hint;
  EXPECT_NE(hint.find("--alignment sim3"), std::string::npos) << hint;
  const EstimateEvaluation same = EvaluateEstimate(truth, truth, frames, options, "same");
  EXPECT_EQ(FrameMismatchHint(truth, truth, frames, options, same), "");
  // Frames wrong each in its own way (tens of mm) are no other world frame.
  Trajectory scattered = truth;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> offset(-30.0, 30.0);
  for (const std::string& name : truth.Names()) {
    scattered = Perturb(scattered, name, {offset(rng), offset(rng), offset(rng)}, 0);
  }
  const EstimateEvaluation wrong = EvaluateEstimate(truth, scattered, frames, options, "wrong");
  EXPECT_EQ(FrameMismatchHint(truth, scattered, frames, options, wrong), "");
  options.alignment = AlignmentType::kSim3;
  const EstimateEvaluation aligned = EvaluateEstimate(truth, other_frame, frames, options, "a");
  EXPECT_EQ(FrameMismatchHint(truth, other_frame, frames, options, aligned), "");
}

TEST(Evaluation, BaseNamesPairFramesAcrossFolders) {
  Trajectory with_folders;
  with_folders.Add("query/000001.png", Rigid3d());
  with_folders.Add("query/000002.png", Rigid3d());
  const Trajectory renamed = WithBaseNames(with_folders, "estimate");
  EXPECT_EQ(renamed.Names(), (std::vector<std::string>{"000001.png", "000002.png"}));
  EXPECT_EQ(BaseName("a/b/c.png"), "c.png");
  EXPECT_EQ(BaseName("c.png"), "c.png");
  Trajectory clash = with_folders;
  clash.Add("db1/000001.png", Rigid3d());
  try {
    WithBaseNames(clash, "estimate");
    FAIL() << "no throw";
  } catch (const Error& error) {
    EXPECT_STREQ(error.what(),
                 "estimate: frames 'query/000001.png' and 'db1/000001.png' share the base name "
                 "'000001.png'; match by full names");
  }
}

}  // namespace
}  // namespace anchorloc
