#include "estimators/absolute_pose.h"

#include <limits>

#include <gtest/gtest.h>

#include "estimators/pose_test_scene.h"

namespace anchorloc {
namespace {

using test::CenterError;
using test::MakePoseScene;
using test::PoseScene;
using test::RotationErrorDeg;

std::vector<Eigen::Vector2d> Normalized(const PoseScene& scene) {
  std::vector<Eigen::Vector2d> normalized;
  for (const auto& pixel : scene.points2D) {
    normalized.push_back(scene.camera.CamFromImg(pixel));
  }
  return normalized;
}

TEST(AbsolutePoseEstimator, ResidualsAreSquaredNormalizedErrors) {
  const Rigid3d cam_from_world;  // Identity.
  const std::vector<Eigen::Vector2d> points2D = {{0.1, 0.2}, {0.0, 0.0}, {0.0, 0.0}};
  const std::vector<Eigen::Vector3d> points3D = {
      {0.2, 0.4, 2.0}, {0.3, 0.4, 1.0}, {0.0, 0.0, -1.0}};
  std::vector<double> residuals;
  AbsolutePoseEstimator::Residuals(points2D, points3D, cam_from_world, &residuals);
  ASSERT_EQ(residuals.size(), 3u);
  EXPECT_NEAR(residuals[0], 0.0, 1e-15);
  EXPECT_NEAR(residuals[1], 0.25, 1e-15);
  EXPECT_EQ(residuals[2], std::numeric_limits<double>::max());  // Behind.
}

TEST(AbsolutePoseEstimator, MinimalSampleContainsTruth) {
  const PoseScene scene = MakePoseScene(3, 0.0, 0.0, 1);
  const auto normalized = Normalized(scene);
  std::vector<Rigid3d> models;
  AbsolutePoseEstimator::Estimate(normalized, scene.points3D, &models);
  double best = std::numeric_limits<double>::infinity();
  for (const Rigid3d& model : models) {
    best = std::min(best, RotationErrorDeg(model, scene.cam_from_world));
  }
  EXPECT_LT(best, 1e-8);
}

// DLT + refinement on 20 noise-free points: exact to 1e-9 (degrees, meters).
TEST(AbsolutePoseRefinementEstimator, DltRecoversPose) {
  const PoseScene scene = MakePoseScene(20, 0.0, 0.0, 2);
  std::vector<Rigid3d> models;
  AbsolutePoseRefinementEstimator::Estimate(Normalized(scene), scene.points3D, &models);
  ASSERT_EQ(models.size(), 1u);
  EXPECT_LT(RotationErrorDeg(models[0], scene.cam_from_world), 1e-9);
  EXPECT_LT(CenterError(models[0], scene.cam_from_world), 1e-9);
}

// From 3 degrees and 0.3 m off, Levenberg-Marquardt converges to the truth.
TEST(AbsolutePoseRefinementEstimator, RefineConvergesFromPerturbedPose) {
  const PoseScene scene = MakePoseScene(50, 0.0, 0.0, 3);
  Rigid3d pose = scene.cam_from_world;
  pose.rotation =
      Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()) * pose.rotation;
  pose.translation += Eigen::Vector3d(0.2, -0.1, 0.2);
  ASSERT_TRUE(AbsolutePoseRefinementEstimator::Refine(Normalized(scene), scene.points3D, &pose));
  EXPECT_LT(RotationErrorDeg(pose, scene.cam_from_world), 1e-9);
  EXPECT_LT(CenterError(pose, scene.cam_from_world), 1e-9);
  Rigid3d unchanged;
  EXPECT_FALSE(AbsolutePoseRefinementEstimator::Refine({Eigen::Vector2d(0, 0)},
                                                       {Eigen::Vector3d(0, 0, 1)}, &unchanged));
}

// The brief's bar: 50% outliers, noise-free -> exactly the true inlier set.
TEST(EstimateAbsolutePose, HalfOutliersGiveExactInlierSet) {
  for (const uint64_t seed : {10, 11, 12, 13, 14}) {
    const PoseScene scene = MakePoseScene(1000, 0.5, 0.0, seed);
    const auto result = EstimateAbsolutePose(AbsolutePoseEstimationOptions(), scene.camera,
                                             scene.points2D, scene.points3D);
    ASSERT_TRUE(result.has_value()) << "seed " << seed;
    EXPECT_EQ(result->num_inliers, 500u);
    EXPECT_EQ(result->inlier_mask, scene.is_inlier) << "seed " << seed;
    EXPECT_LT(RotationErrorDeg(result->cam_from_world, scene.cam_from_world), 1e-8);
    EXPECT_LT(CenterError(result->cam_from_world, scene.cam_from_world), 1e-8);
  }
}

// The brief's bar: with 1 px noise the pose is within 0.1 degrees and 0.1% of
// the scene size (bounding-box diagonal) of the truth.
TEST(EstimateAbsolutePose, OnePixelNoiseGivesAccuratePose) {
  for (const uint64_t seed : {20, 21, 22, 23, 24}) {
    const PoseScene scene = MakePoseScene(1000, 0.5, 1.0, seed);
    AbsolutePoseEstimationOptions options;
    options.ransac_options.max_error = 4.0;  // 4 sigma.
    const auto result = EstimateAbsolutePose(options, scene.camera, scene.points2D, scene.points3D);
    ASSERT_TRUE(result.has_value()) << "seed " << seed;
    EXPECT_LT(RotationErrorDeg(result->cam_from_world, scene.cam_from_world), 0.1);
    EXPECT_LT(CenterError(result->cam_from_world, scene.cam_from_world), 1e-3 * scene.scene_size);
    // All true inliers lie within 4 sigma but for ~0.03%; no outlier is
    // within 4 px of the (nearly exact) pose's projection.
    size_t num_true_inliers_found = 0, num_outliers_accepted = 0;
    for (size_t i = 0; i < 1000; ++i) {
      num_true_inliers_found += result->inlier_mask[i] && scene.is_inlier[i];
      num_outliers_accepted += result->inlier_mask[i] && !scene.is_inlier[i];
    }
    EXPECT_GE(num_true_inliers_found, 495u);
    EXPECT_EQ(num_outliers_accepted, 0u);
  }
}

TEST(EstimateAbsolutePose, FixedSeedIsRepeatable) {
  const PoseScene scene = MakePoseScene(300, 0.6, 1.0, 30);
  const AbsolutePoseEstimationOptions options;
  const auto a = EstimateAbsolutePose(options, scene.camera, scene.points2D, scene.points3D);
  const auto b = EstimateAbsolutePose(options, scene.camera, scene.points2D, scene.points3D);
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_EQ(a->num_trials, b->num_trials);
  EXPECT_EQ(a->inlier_mask, b->inlier_mask);
  EXPECT_EQ(a->cam_from_world.translation, b->cam_from_world.translation);
}

TEST(EstimateAbsolutePose, PureOutliersGiveNoPose) {
  PoseScene scene = MakePoseScene(200, 1.0, 0.0, 40);
  EXPECT_FALSE(EstimateAbsolutePose(AbsolutePoseEstimationOptions(), scene.camera, scene.points2D,
                                    scene.points3D)
                   .has_value());
  // Too few correspondences for RANSAC at all.
  scene.points2D.resize(2);
  scene.points3D.resize(2);
  EXPECT_FALSE(EstimateAbsolutePose(AbsolutePoseEstimationOptions(), scene.camera, scene.points2D,
                                    scene.points3D)
                   .has_value());
}

TEST(EstimateAbsolutePose, BrokenPreconditionsThrow) {
  const PoseScene scene = MakePoseScene(20, 0.0, 0.0, 50);
  std::vector<Eigen::Vector3d> fewer = scene.points3D;
  fewer.pop_back();
  const AbsolutePoseEstimationOptions options;
  EXPECT_THROW(EstimateAbsolutePose(options, scene.camera, scene.points2D, fewer), Error);
  AbsolutePoseEstimationOptions bad = options;
  bad.ransac_options.max_error = -1.0;
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(EstimateAbsolutePose(bad, scene.camera, scene.points2D, scene.points3D), Error);
  bad = options;
  bad.min_num_inliers = 2;
  EXPECT_FALSE(bad.Check());
  Camera broken = scene.camera;
  broken.params.pop_back();
  EXPECT_THROW(EstimateAbsolutePose(options, broken, scene.points2D, scene.points3D), Error);
}

}  // namespace
}  // namespace anchorloc
