// CheckTruthAgainstMatches on a database written here (eval_test_util.h's
// arc: 8 cameras around 300 points, keypoints with 0.3 px noise). The true
// poses agree with its matches; one turned by a few degrees about its centre,
// its rotation inverted, or a wrong truth camera, does not. An estimate's
// poses are checked against the same matches as the truth's.
#include "eval/truth_check.h"

#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

#include <gtest/gtest.h>

#include "eval/eval_test_util.h"
#include "eval/trajectory_evaluation.h"
#include "scene/database.h"
#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {

constexpr int kNumImages = 8;

// The arc's truth with frame `changed` at `cam_from_world`.
Trajectory TruthWith(int changed, const Rigid3d& cam_from_world) {
  Trajectory truth;
  for (int i = 0; i < kNumImages; ++i) {
    truth.Add(test::FrameName(i), i == changed ? cam_from_world : test::ArcCamFromWorld(i));
  }
  return truth;
}

class TruthCheckTest : public ::testing::Test {
 protected:
  void SetUp() override { test::WriteArcDatabase(dir_ / "database.db", kNumImages); }
  test::TempDir dir_{"truth_check"};
};

TEST_F(TruthCheckTest, TheTruePosesAgreeWithTheMatches) {
  const Database database = Database::Open(dir_ / "database.db");
  const TruthCheck check =
      CheckTruthAgainstMatches(database, test::ArcTrajectory(kNumImages), {}, false);
  ASSERT_EQ(check.frames.size(), static_cast<size_t>(kNumImages));
  EXPECT_EQ(check.num_pairs, 27u);  // 28 pairs; (0, 7) has 20 matches of the 30 needed
  EXPECT_EQ(check.frames.front().num_pairs, 6u);
  EXPECT_TRUE(check.Disagreeing().empty());
  // 0.3 px noise in each image: a match's Sampson distance is about 0.3 px
  // (the medians came out 0.17 to 0.22); every pair's median within 0.4 px.
  for (const FrameTruthCheck& frame : check.frames) {
    EXPECT_LT(frame.best_pair_error_px, 0.4) << frame.name;
    EXPECT_LT(frame.median_pair_error_px, 0.4) << frame.name;
  }
  EXPECT_GT(check.MedianBestPairErrorPx(), 0.05);
  EXPECT_LT(check.MedianBestPairErrorPx(), 0.4);
}

TEST_F(TruthCheckTest, AFrameTurnedByAFewDegreesDisagrees) {
  const Database database = Database::Open(dir_ / "database.db");
  const Rigid3d turned =
      test::TurnedAboutItsCentre(test::ArcCamFromWorld(3), 3.0, Eigen::Vector3d(1, 2, 0));
  const TruthCheck check = CheckTruthAgainstMatches(database, TruthWith(3, turned), {}, false);
  const std::vector<const FrameTruthCheck*> disagreeing = check.Disagreeing();
  ASSERT_EQ(disagreeing.size(), 1u);
  EXPECT_EQ(disagreeing[0]->name, test::FrameName(3));
  // 3 degrees at 400 px focal length move points by about 21 px, the axis's
  // part across the (horizontal) epipolar lines about 9 px.
  EXPECT_GT(disagreeing[0]->best_pair_error_px, 2.0);
  // Its partners keep a pair that agrees.
  for (const FrameTruthCheck& frame : check.frames) {
    if (frame.name != test::FrameName(3)) {
      EXPECT_LT(frame.best_pair_error_px, 0.4) << frame.name;
    }
  }
}

TEST_F(TruthCheckTest, AnInvertedRotationDisagrees) {
  const Database database = Database::Open(dir_ / "database.db");
  const Rigid3d truth = test::ArcCamFromWorld(5);
  const Eigen::Quaterniond inverse = truth.rotation.conjugate();
  const Rigid3d inverted(inverse, -(inverse * truth.Inverse().translation));
  const TruthCheck check = CheckTruthAgainstMatches(database, TruthWith(5, inverted), {}, false);
  ASSERT_EQ(check.Disagreeing().size(), 1u);
  EXPECT_EQ(check.Disagreeing()[0]->name, test::FrameName(5));
}

TEST_F(TruthCheckTest, MeasuresAFrameWithItsTruthCamera) {
  const Database database = Database::Open(dir_ / "database.db");
  // Frame 3's truth camera has a focal length of 300 px where its keypoints
  // were made with 400: its rays are then 33% wider off centre.
  std::unordered_map<std::string, Camera> truth_cameras = {
      {test::FrameName(3), Camera::Create(1, CameraModelId::kSimpleRadial, 300, 640, 480)}};
  const TruthCheck check = CheckTruthAgainstMatches(database, test::ArcTrajectory(kNumImages), {},
                                                    false, &truth_cameras);
  ASSERT_EQ(check.Disagreeing().size(), 1u);
  EXPECT_EQ(check.Disagreeing()[0]->name, test::FrameName(3));
  // The database's own camera (400 px) for it: all agree.
  truth_cameras[test::FrameName(3)] = database.ReadCamera(1);
  EXPECT_TRUE(
      CheckTruthAgainstMatches(database, test::ArcTrajectory(kNumImages), {}, false, &truth_cameras)
          .Disagreeing()
          .empty());
}

TEST_F(TruthCheckTest, PairsByBaseNameAndSkipsImagesWithoutTruth) {
  test::TempDir dir("truth_check_base_names");
  test::WriteArcDatabase(dir / "database.db", kNumImages, "video/");
  const Database database = Database::Open(dir / "database.db");
  EXPECT_TRUE(CheckTruthAgainstMatches(database, test::ArcTrajectory(kNumImages), {}, false)
                  .frames.empty());
  const TruthCheck check = CheckTruthAgainstMatches(database, test::ArcTrajectory(5), {}, true);
  EXPECT_EQ(check.frames.size(), 5u);
  EXPECT_EQ(check.num_pairs, 10u);
  EXPECT_TRUE(check.Disagreeing().empty());
}

TEST_F(TruthCheckTest, RefusesInvalidOptions) {
  const Database database = Database::Open(dir_ / "database.db");
  TruthCheckOptions options;
  options.max_error_px = 0;
  EXPECT_THROW(CheckTruthAgainstMatches(database, test::ArcTrajectory(kNumImages), options, false),
               Error);
  options = {};
  options.min_num_matches = 0;
  EXPECT_THROW(CheckTruthAgainstMatches(database, test::ArcTrajectory(kNumImages), options, false),
               Error);
}

// `estimate` checked against the arc's matches, evaluated on the arc's
// frames `frames` and aligned as `alignment` says.
EstimateMatchCheck CheckOnArc(const Database& database, const Trajectory& truth,
                              const Trajectory& estimate, const std::vector<int>& frames,
                              AlignmentType alignment) {
  std::vector<std::string> names;
  for (const int i : frames) names.push_back(test::FrameName(i));
  EvaluationOptions options;
  options.alignment = alignment;
  const EstimateEvaluation evaluation = EvaluateEstimate(truth, estimate, names, options, "e");
  const TruthFrameMatches matches = ReadTruthFrameMatches(database, truth, false);
  return CheckEstimateAgainstMatches(matches, truth, CheckTruthAgainstMatches(matches, truth, {}),
                                     estimate, evaluation, {});
}

TEST_F(TruthCheckTest, AnEstimateAtTheTruePosesAgreesAsTheTruthDoes) {
  const Database database = Database::Open(dir_ / "database.db");
  const Trajectory truth = test::ArcTrajectory(kNumImages);
  // The truth itself, and the truth in another world frame brought back by
  // a sim3 alignment (to 1e-9 px: rounding).
  const EstimateMatchCheck same =
      CheckOnArc(database, truth, truth, {1, 2, 4, 5}, AlignmentType::kNone);
  EXPECT_EQ(same.num_frames, 4u);
  EXPECT_NEAR(same.median_error_px, same.truth_median_error_px, 1e-12);
  EXPECT_EQ(same.num_below_truth, 0u);
  EXPECT_GT(same.median_error_px, 0.05);
  const Trajectory moved = test::TransformTrajectory(
      truth, 2.5, Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())),
      Eigen::Vector3d(4, -1, 9));
  const EstimateMatchCheck aligned =
      CheckOnArc(database, truth, moved, {1, 2, 4, 5}, AlignmentType::kSim3);
  EXPECT_EQ(aligned.num_frames, 4u);
  EXPECT_NEAR(aligned.median_error_px, same.median_error_px, 1e-9);
}

TEST_F(TruthCheckTest, TheImagesExplainAnEstimateBetterThanATruthTurnedOffThem) {
  const Database database = Database::Open(dir_ / "database.db");
  // The truth of frame 3 turned by 0.5 degrees; the estimate holds the
  // poses the keypoints were made at.
  const Trajectory truth = TruthWith(
      3, test::TurnedAboutItsCentre(test::ArcCamFromWorld(3), 0.5, Eigen::Vector3d(1, 2, 0)));
  EXPECT_TRUE(CheckTruthAgainstMatches(database, truth, {}, false)
                  .Disagreeing()
                  .empty());  // 0.5 degrees stay below 2 px
  const EstimateMatchCheck check =
      CheckOnArc(database, truth, test::ArcTrajectory(kNumImages), {3}, AlignmentType::kNone);
  ASSERT_EQ(check.num_frames, 1u);
  EXPECT_EQ(check.num_below_truth, 1u);
  ASSERT_EQ(check.frames.size(), 1u);
  EXPECT_EQ(check.frames[0].name, test::FrameName(3));
  EXPECT_EQ(check.frames[0].error_px, check.median_error_px);
  EXPECT_EQ(check.frames[0].truth_error_px, check.truth_median_error_px);
  // 0.3 px keypoint noise: about 0.2 px at the right pose; 0.5 degrees at
  // 400 px move the points by 3.5 px, some of it across the epipolar lines
  // (1.09 px came out).
  EXPECT_LT(check.median_error_px, 0.3);
  EXPECT_GT(check.truth_median_error_px, check.median_error_px + 0.3);
}

TEST_F(TruthCheckTest, AnEstimateIsCheckedWithItsOwnReferenceImages) {
  const Database database = Database::Open(dir_ / "database.db");
  const Trajectory truth = test::ArcTrajectory(kNumImages);
  // The whole arc in a world frame of its own (a mapper's model), not
  // aligned: its frames agree with each other as the truth's do.
  const Trajectory moved = test::TransformTrajectory(
      truth, 0.4, Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d(0, 1, 1).normalized())),
      Eigen::Vector3d(-3, 2, 1));
  const EstimateMatchCheck own =
      CheckOnArc(database, truth, moved, {1, 2, 4, 5}, AlignmentType::kNone);
  EXPECT_EQ(own.num_frames, 4u);
  EXPECT_NEAR(own.median_error_px, own.truth_median_error_px, 1e-9);
  // Without its reference images (0, 3, 6, 7) the evaluated frames meet the
  // true poses of the others: hundreds of pixels off.
  Trajectory queries;
  for (const int i : {1, 2, 4, 5}) queries.Add(test::FrameName(i), *moved.Find(test::FrameName(i)));
  const EstimateMatchCheck mixed =
      CheckOnArc(database, truth, queries, {1, 2, 4, 5}, AlignmentType::kNone);
  EXPECT_EQ(mixed.num_frames, 4u);
  EXPECT_GT(mixed.median_error_px, 10.0);
}

TEST_F(TruthCheckTest, AnEstimateIsCheckedOnTheFramesItRegistered) {
  const Database database = Database::Open(dir_ / "database.db");
  const Trajectory truth = test::ArcTrajectory(kNumImages);
  Trajectory partial;
  for (const int i : {0, 2, 3, 6}) partial.Add(test::FrameName(i), test::ArcCamFromWorld(i));
  const EstimateMatchCheck registered =
      CheckOnArc(database, truth, partial, {1, 2, 3, 4, 5}, AlignmentType::kNone);
  EXPECT_EQ(registered.num_frames, 2u);
  ASSERT_EQ(registered.frames.size(), 2u);  // in the evaluation's order
  EXPECT_EQ(registered.frames[0].name, test::FrameName(2));
  EXPECT_EQ(registered.frames[1].name, test::FrameName(3));
  // A sim3 alignment on two common frames fails: nothing is checked.
  const EstimateMatchCheck unaligned =
      CheckOnArc(database, truth, partial, {1, 2, 3, 4, 5}, AlignmentType::kSim3);
  EXPECT_EQ(unaligned.num_frames, 0u);
  EXPECT_TRUE(std::isnan(unaligned.median_error_px));
}

}  // namespace
}  // namespace anchorloc
