#include "estimators/relative_pose.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "estimators/pose_test_scene.h"
#include "geometry/epipolar.h"
#include "util/error.h"

namespace anchorloc {
namespace {

using test::DefaultPoseSceneCamera;
using test::RotationErrorDeg;

// Two views of num_points points at depths [2, 12] m of view 1; view 2 is
// cam2_from_cam1. The last round(outlier_ratio * num_points) pixels of view
// 2 are random (at least 50 px from the truth); the others get Gaussian
// noise of sigma noise_px in both views.
struct TwoViewScene {
  Camera camera = DefaultPoseSceneCamera();
  Rigid3d cam2_from_cam1;
  std::vector<Eigen::Vector2d> points1, points2;
  std::vector<char> is_inlier;
};

TwoViewScene MakeTwoViewScene(const Rigid3d& cam2_from_cam1, size_t num_points,
                              double outlier_ratio, double noise_px, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  TwoViewScene scene;
  scene.cam2_from_cam1 = cam2_from_cam1;
  const size_t num_outliers = static_cast<size_t>(std::lround(outlier_ratio * num_points));
  while (scene.points1.size() < num_points) {
    const Eigen::Vector2d pixel(1920.0 * uniform(rng), 1080.0 * uniform(rng));
    const Eigen::Vector3d in_cam1 =
        (2.0 + 10.0 * uniform(rng)) * scene.camera.CamFromImg(pixel).homogeneous();
    const Eigen::Vector3d in_cam2 = cam2_from_cam1 * in_cam1;
    if (in_cam2.z() < 0.5) continue;
    const Eigen::Vector2d pixel2 = scene.camera.ImgFromCam(in_cam2);
    if (pixel2.x() < 0 || pixel2.x() > 1920 || pixel2.y() < 0 || pixel2.y() > 1080) continue;
    const bool inlier = scene.points1.size() + num_outliers < num_points;
    scene.points1.push_back(pixel + noise_px * Eigen::Vector2d(normal(rng), normal(rng)));
    if (inlier) {
      scene.points2.push_back(pixel2 + noise_px * Eigen::Vector2d(normal(rng), normal(rng)));
    } else {
      Eigen::Vector2d outlier;
      do {
        outlier = Eigen::Vector2d(1920.0 * uniform(rng), 1080.0 * uniform(rng));
      } while ((outlier - pixel2).norm() < 50.0);
      scene.points2.push_back(outlier);
    }
    scene.is_inlier.push_back(inlier ? 1 : 0);
  }
  return scene;
}

// A sideways step and a forward one, each with a few degrees of turn.
Rigid3d Sideways() {
  return Rigid3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.08, Eigen::Vector3d(0.2, 1, 0.1).normalized())),
      Eigen::Vector3d(-0.6, 0.1, 0.05));
}
Rigid3d Forward() {
  return Rigid3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.03, Eigen::Vector3d(1, 0.3, 0).normalized())),
      Eigen::Vector3d(0.02, -0.03, -0.5));
}

double TranslationAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// Noise-free pairs: the eight points of a minimal sample give back E and
// the pose to 1e-6 degrees, sideways and forward (the epipole in the image).
TEST(EstimateRelativePose, ExactOnNoiseFreePairs) {
  for (const Rigid3d& truth : {Sideways(), Forward()}) {
    const TwoViewScene scene = MakeTwoViewScene(truth, 60, 0.0, 0.0, 3);
    const std::optional<RelativePoseResult> result = EstimateRelativePose(
        RelativePoseOptions(), scene.camera, scene.camera, scene.points1, scene.points2);
    ASSERT_TRUE(result.has_value());
    EXPECT_EQ(result->num_inliers, 60u);
    EXPECT_LT(RotationErrorDeg(result->cam2_from_cam1, truth), 1e-6);
    EXPECT_LT(TranslationAngleDeg(result->cam2_from_cam1.translation, truth.translation), 1e-6);
    EXPECT_NEAR(result->cam2_from_cam1.translation.norm(), 1.0, 1e-12);
  }
}

// 1 px noise and 40% outliers among 400 pairs: the pose within 0.1 degrees
// of turn and 1 degree of direction; at least 95% of the inliers found and
// at most 2% of the outliers taken (those within 4 px of an epipolar line).
TEST(EstimateRelativePose, RobustToNoiseAndOutliers) {
  for (const uint64_t seed : {1, 2, 3}) {
    for (const Rigid3d& truth : {Sideways(), Forward()}) {
      const TwoViewScene scene = MakeTwoViewScene(truth, 400, 0.4, 1.0, seed);
      const std::optional<RelativePoseResult> result = EstimateRelativePose(
          RelativePoseOptions(), scene.camera, scene.camera, scene.points1, scene.points2);
      ASSERT_TRUE(result.has_value());
      EXPECT_LT(RotationErrorDeg(result->cam2_from_cam1, truth), 0.1);
      EXPECT_LT(TranslationAngleDeg(result->cam2_from_cam1.translation, truth.translation), 1.0);
      size_t found = 0, taken = 0;
      for (size_t i = 0; i < scene.is_inlier.size(); ++i) {
        if (!result->inlier_mask[i]) continue;
        (scene.is_inlier[i] ? found : taken) += 1;
      }
      EXPECT_GE(found, static_cast<size_t>(0.95 * 240));
      EXPECT_LE(taken, static_cast<size_t>(0.02 * 160));
    }
  }
}

// The four poses of E = [t]_x R hold the truth once (rotation and the
// direction of t), and PoseFromEssentialMatrix picks it.
TEST(DecomposeEssentialMatrix, OneOfTheFourPosesIsTheTruthAndCheiralityFindsIt) {
  const Rigid3d truth = Sideways();
  const Eigen::Matrix3d essential = EssentialMatrixFromRelativePose(truth);
  Eigen::Matrix3d rotation1, rotation2;
  Eigen::Vector3d translation;
  DecomposeEssentialMatrix(essential, &rotation1, &rotation2, &translation);
  int matches = 0;
  for (const Eigen::Matrix3d& rotation : {rotation1, rotation2}) {
    EXPECT_NEAR(rotation.determinant(), 1.0, 1e-12);
    for (const double sign : {1.0, -1.0}) {
      const bool same_rotation =
          Eigen::Quaterniond(rotation).angularDistance(truth.rotation) < 1e-9;
      const bool same_direction = TranslationAngleDeg(sign * translation, truth.translation) < 1e-6;
      matches += same_rotation && same_direction ? 1 : 0;
    }
  }
  EXPECT_EQ(matches, 1);

  const TwoViewScene scene = MakeTwoViewScene(truth, 30, 0.0, 0.0, 5);
  std::vector<Eigen::Vector2d> normalized1, normalized2;
  for (size_t i = 0; i < scene.points1.size(); ++i) {
    normalized1.push_back(scene.camera.CamFromImg(scene.points1[i]));
    normalized2.push_back(scene.camera.CamFromImg(scene.points2[i]));
  }
  size_t num_in_front = 0;
  const std::optional<Rigid3d> pose = PoseFromEssentialMatrix(
      essential, normalized1, normalized2, std::vector<char>(30, 1), &num_in_front);
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(num_in_front, 30u);
  EXPECT_LT(RotationErrorDeg(*pose, truth), 1e-6);
  EXPECT_LT(TranslationAngleDeg(pose->translation, truth.translation), 1e-6);
}

TEST(EstimateRelativePose, TooFewPairsAndBadInputs) {
  const TwoViewScene scene = MakeTwoViewScene(Sideways(), 14, 0.0, 0.0, 9);
  const RelativePoseOptions options;  // 15 inliers at least
  EXPECT_FALSE(
      EstimateRelativePose(options, scene.camera, scene.camera, scene.points1, scene.points2));
  std::vector<Eigen::Vector2d> shorter = scene.points2;
  shorter.pop_back();
  EXPECT_THROW(EstimateRelativePose(options, scene.camera, scene.camera, scene.points1, shorter),
               Error);
  RelativePoseOptions bad = options;
  bad.min_num_inliers = 7;
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(EstimateRelativePose(bad, scene.camera, scene.camera, scene.points1, scene.points2),
               Error);
  // Eight-point on fewer than 8 pairs: no model.
  std::vector<Eigen::Matrix3d> models;
  EssentialMatrixEightPointEstimator::Estimate(
      std::vector<Eigen::Vector2d>(7, Eigen::Vector2d::Zero()),
      std::vector<Eigen::Vector2d>(7, Eigen::Vector2d::Zero()), &models);
  EXPECT_TRUE(models.empty());
}

}  // namespace
}  // namespace anchorloc
