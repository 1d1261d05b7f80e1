#include "eval/trajectory_alignment.h"

#include <gtest/gtest.h>

#include "eval/eval_test_util.h"

namespace anchorloc {
namespace {

// The brief's bound: a known similarity is recovered to 1e-9 (mm, degrees,
// and relative on the transform's parameters).
constexpr double kRecoveryTolerance = 1e-9;

// A similarity with nontrivial scale, rotation and translation.
Sim3d KnownSimilarity() {
  return Sim3d(
      0.37, Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, -0.5, 1).normalized())),
      Eigen::Vector3d(250, -40, 13));
}

// The truth expressed in another world frame: estimate_world = S^-1 truth_world.
Trajectory InEstimateFrame(const Trajectory& truth, const Sim3d& truth_from_estimate) {
  const Sim3d estimate_from_truth = truth_from_estimate.Inverse();
  return test::TransformTrajectory(truth, estimate_from_truth.scale, estimate_from_truth.rotation,
                                   estimate_from_truth.translation);
}

EvaluationOptions WithAlignment(AlignmentType type) {
  EvaluationOptions options;
  options.alignment = type;
  return options;
}

TEST(Alignment, Sim3RecoversAKnownSimilarity) {
  const Trajectory truth = test::MakeHelixTrajectory(90);
  const Sim3d truth_from_estimate = KnownSimilarity();
  const Trajectory estimate = InEstimateFrame(truth, truth_from_estimate);
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const EstimateEvaluation evaluation =
      EvaluateEstimate(truth, estimate, frames, WithAlignment(AlignmentType::kSim3), "sim3");
  ASSERT_TRUE(evaluation.alignment.success);
  const Sim3d& recovered = evaluation.alignment.truth_from_estimate_world;
  EXPECT_NEAR(recovered.scale, truth_from_estimate.scale, kRecoveryTolerance);
  EXPECT_LT(recovered.rotation.angularDistance(truth_from_estimate.rotation), kRecoveryTolerance);
  EXPECT_LT((recovered.translation - truth_from_estimate.translation).norm(),
            kRecoveryTolerance * 250);
  EXPECT_EQ(evaluation.alignment.num_inliers, 90u);
  for (const FrameEvaluation& frame : evaluation.frames) {
    EXPECT_LT(frame.position_error_mm, kRecoveryTolerance) << frame.name;
    EXPECT_LT(frame.rotation_error_deg, kRecoveryTolerance) << frame.name;
    EXPECT_TRUE(frame.alignment_inlier);
  }
  // Without alignment the same estimate is far off.
  const EstimateEvaluation unaligned =
      EvaluateEstimate(truth, estimate, frames, WithAlignment(AlignmentType::kNone), "none");
  EXPECT_GT(unaligned.summary.median_position_error_mm, 10.0);
}

TEST(Alignment, Sim3IgnoresWronglyRegisteredFrames) {
  const Trajectory truth = test::MakeHelixTrajectory(100);
  // Every 5th frame displaced by 50 mm in the truth frame before mapping: 20% outliers.
  Trajectory displaced;
  for (size_t i = 0; i < truth.Size(); ++i) {
    Rigid3d world_from_cam = truth.Find(test::FrameName(i))->Inverse();
    if (i % 5 == 0) world_from_cam.translation += Eigen::Vector3d(30, -40, 0);
    displaced.Add(test::FrameName(i), world_from_cam.Inverse());
  }
  const Trajectory estimate = InEstimateFrame(displaced, KnownSimilarity());
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const EstimateEvaluation evaluation =
      EvaluateEstimate(truth, estimate, frames, WithAlignment(AlignmentType::kSim3), "sim3");
  ASSERT_TRUE(evaluation.alignment.success);
  EXPECT_EQ(evaluation.alignment.num_inliers, 80u);
  for (size_t i = 0; i < frames.size(); ++i) {
    const FrameEvaluation& frame = evaluation.frames[i];
    EXPECT_EQ(frame.alignment_inlier, i % 5 != 0) << frame.name;
    EXPECT_NEAR(frame.position_error_mm, i % 5 == 0 ? 50.0 : 0.0, kRecoveryTolerance) << frame.name;
  }
  EXPECT_EQ(evaluation.summary.num_wrong, 20u);
}

TEST(Alignment, Se3FitsRigidMotionButNotScale) {
  const Trajectory truth = test::MakeHelixTrajectory(40);
  const Sim3d rigid(1.0, KnownSimilarity().rotation, KnownSimilarity().translation);
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const EstimateEvaluation exact = EvaluateEstimate(truth, InEstimateFrame(truth, rigid), frames,
                                                    WithAlignment(AlignmentType::kSe3), "se3");
  ASSERT_TRUE(exact.alignment.success);
  EXPECT_NEAR(exact.alignment.truth_from_estimate_world.scale, 1.0, 0.0);
  EXPECT_LT(exact.summary.mean_position_error_mm, kRecoveryTolerance);
  // A scaled estimate (0.37) cannot be explained by a rigid motion: no three
  // of its frames fit within 5 mm, so it is reported as not aligned; sim3 fits it.
  const Trajectory scaled = InEstimateFrame(truth, KnownSimilarity());
  const EstimateEvaluation se3 =
      EvaluateEstimate(truth, scaled, frames, WithAlignment(AlignmentType::kSe3), "se3");
  EXPECT_FALSE(se3.alignment.success);
  EXPECT_EQ(se3.summary.num_measured, 0u);
  const EstimateEvaluation sim3 =
      EvaluateEstimate(truth, scaled, frames, WithAlignment(AlignmentType::kSim3), "sim3");
  EXPECT_LT(sim3.summary.mean_position_error_mm, kRecoveryTolerance);
}

TEST(Alignment, TooFewOrCollinearFramesAreNotAligned) {
  const Trajectory truth = test::MakeHelixTrajectory(20);
  Trajectory two;
  for (size_t i = 0; i < 2; ++i) two.Add(test::FrameName(i), *truth.Find(test::FrameName(i)));
  const auto frames = SelectEvaluationFrames(truth, {}, {});
  const EstimateEvaluation evaluation =
      EvaluateEstimate(truth, two, frames, WithAlignment(AlignmentType::kSim3), "two");
  EXPECT_FALSE(evaluation.alignment.success);
  EXPECT_EQ(evaluation.summary.num_registered, 2u);
  EXPECT_EQ(evaluation.summary.num_measured, 0u);
  EXPECT_TRUE(std::isnan(evaluation.summary.mean_position_error_mm));

  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(i, 2 * i, 3 * i);
  std::vector<char> mask;
  const AlignmentResult collinear =
      AlignCameraCenters(line, line, WithAlignment(AlignmentType::kSim3), &mask);
  EXPECT_FALSE(collinear.success);
  EXPECT_EQ(mask, std::vector<char>(10, 0));
}

TEST(Alignment, InlierThresholdIsInMillimetres) {
  // Centres in metres (mm_per_unit 1000): a 3 mm displacement is an outlier at
  // a 2 mm threshold and an inlier at 5 mm.
  std::vector<Eigen::Vector3d> truth;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (int i = 0; i < 30; ++i) truth.emplace_back(uniform(rng), uniform(rng), uniform(rng));
  std::vector<Eigen::Vector3d> estimate = truth;
  estimate[7] += Eigen::Vector3d(0.003, 0, 0);
  EvaluationOptions options = WithAlignment(AlignmentType::kSim3);
  options.mm_per_unit = 1000;
  std::vector<char> mask;
  options.alignment_max_error_mm = 2;
  EXPECT_EQ(AlignCameraCenters(estimate, truth, options, &mask).num_inliers, 29u);
  EXPECT_EQ(mask[7], 0);
  options.alignment_max_error_mm = 5;
  EXPECT_EQ(AlignCameraCenters(estimate, truth, options, &mask).num_inliers, 30u);
}

}  // namespace
}  // namespace anchorloc
