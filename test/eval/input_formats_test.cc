// TUM files and COLMAP models (binary and text) holding the same poses give
// the same evaluation, whatever the image ids.
#include <gtest/gtest.h>

#include "eval/eval_test_util.h"
#include "eval/trajectory_evaluation.h"
#include "eval/trajectory_io.h"
#include "scene/reconstruction_io.h"
#include "support/test_support.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

// Inputs differ by TUM/text rounding only (relative 1e-16 on values of
// order 100), so every error agrees to 1e-9 mm / degrees.
constexpr double kSameNumbersTolerance = 1e-9;

TEST(InputFormats, TumAndColmapInputsGiveTheSameNumbers) {
  test::TempDir dir("formats");
  const Trajectory truth = test::MakeHelixTrajectory(80);
  // The estimate: the truth with up to 2 mm noise, 10% of frames 20 mm off,
  // frames 70.. missing, in a scaled and rotated world.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> noise(-1.1, 1.1);
  Trajectory noisy;
  for (size_t i = 0; i < 70; ++i) {
    Rigid3d world_from_cam = truth.Find(test::FrameName(i))->Inverse();
    world_from_cam.translation += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (i % 10 == 3) world_from_cam.translation.x() += 20;
    noisy.Add(test::FrameName(i), world_from_cam.Inverse());
  }
  const Trajectory estimate = test::TransformTrajectory(
      noisy, 2.5, Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(1, 2, 3));

  fs::create_directories(dir / "truth");
  fs::create_directories(dir / "bin");
  fs::create_directories(dir / "txt");
  WriteReconstructionBinary(test::MakeReconstruction(truth), dir / "truth");
  WriteTumTrajectory(truth, dir / "truth.tum");
  // Ids unrelated to the truth's: frames pair by name.
  WriteReconstructionBinary(test::MakeReconstruction(estimate, 500, 3), dir / "bin");
  WriteReconstructionText(test::MakeReconstruction(estimate, 9000, 1), dir / "txt");
  WriteTumTrajectory(estimate, dir / "estimate.tum");

  EvaluationOptions options;
  options.alignment = AlignmentType::kSim3;
  const Trajectory truth_model = ReadTrajectory(dir / "truth");
  const auto frames = SelectEvaluationFrames(truth_model, {}, {});
  std::vector<EstimateEvaluation> evaluations;
  for (const char* input : {"bin", "txt", "estimate.tum"}) {
    evaluations.push_back(
        EvaluateEstimate(truth_model, ReadTrajectory(dir / input), frames, options, input));
  }
  // The truth as TUM as well.
  const Trajectory truth_tum = ReadTrajectory(dir / "truth.tum");
  evaluations.push_back(EvaluateEstimate(truth_tum, ReadTrajectory(dir / "estimate.tum"),
                                         SelectEvaluationFrames(truth_tum, {}, {}), options,
                                         "tum/tum"));

  const EstimateEvaluation& reference = evaluations.front();
  EXPECT_EQ(reference.summary.num_registered, 70u);
  EXPECT_EQ(reference.summary.num_wrong, 7u);
  EXPECT_EQ(reference.alignment.num_inliers, 63u);
  EXPECT_NEAR(reference.alignment.truth_from_estimate_world.scale, 1 / 2.5, 1e-3);
  for (const EstimateEvaluation& evaluation : evaluations) {
    SCOPED_TRACE(evaluation.label);
    const EstimateSummary& a = reference.summary;
    const EstimateSummary& b = evaluation.summary;
    EXPECT_EQ(a.num_frames, b.num_frames);
    EXPECT_EQ(a.num_registered, b.num_registered);
    EXPECT_EQ(a.num_within_threshold, b.num_within_threshold);
    EXPECT_EQ(a.num_wrong, b.num_wrong);
    EXPECT_EQ(reference.alignment.num_inliers, evaluation.alignment.num_inliers);
    EXPECT_NEAR(a.mean_position_error_mm, b.mean_position_error_mm, kSameNumbersTolerance);
    EXPECT_NEAR(a.median_position_error_mm, b.median_position_error_mm, kSameNumbersTolerance);
    EXPECT_NEAR(a.median_rotation_error_deg, b.median_rotation_error_deg, kSameNumbersTolerance);
    ASSERT_EQ(reference.frames.size(), evaluation.frames.size());
    for (size_t i = 0; i < reference.frames.size(); ++i) {
      const FrameEvaluation& fa = reference.frames[i];
      const FrameEvaluation& fb = evaluation.frames[i];
      EXPECT_EQ(fa.name, fb.name);
      EXPECT_EQ(fa.registered, fb.registered);
      if (!fa.registered) continue;
      EXPECT_NEAR(fa.position_error_mm, fb.position_error_mm, kSameNumbersTolerance) << fa.name;
      EXPECT_NEAR(fa.rotation_error_deg, fb.rotation_error_deg, kSameNumbersTolerance) << fa.name;
    }
  }
}

}  // namespace
}  // namespace anchorloc
