#include "estimators/pose_refinement.h"

#include <gtest/gtest.h>

#include "estimators/pose_test_scene.h"
#include "util/error.h"

namespace anchorloc {
namespace {

using test::CenterError;
using test::MakePoseScene;
using test::PoseScene;
using test::RotationErrorDeg;

// 1 degree and ~17 cm away from the truth.
Rigid3d Perturbed(const Rigid3d& pose) {
  Rigid3d perturbed = pose;
  perturbed.rotation =
      Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d(3, -1, 2).normalized()) * pose.rotation;
  perturbed.translation += Eigen::Vector3d(0.1, -0.1, 0.1);
  return perturbed;
}

// Noise-free data through each camera model: the truth to 1e-7 degrees /
// meters, distortion included (the residual runs through the model itself).
TEST(RefineAbsolutePose, ConvergesToTruthForEachCameraModel) {
  for (const CameraModelId model_id :
       {CameraModelId::kSimplePinhole, CameraModelId::kPinhole, CameraModelId::kSimpleRadial,
        CameraModelId::kRadial, CameraModelId::kOpenCV, CameraModelId::kOpenCVFisheye,
        CameraModelId::kFullOpenCV, CameraModelId::kSimpleRadialFisheye,
        CameraModelId::kRadialFisheye}) {
    Camera camera = Camera::Create(1, model_id, 900.0, 1920, 1080);
    for (const size_t idx : camera.ExtraParamsIdxs()) {
      camera.params[idx] = 0.01;
    }
    const PoseScene scene = MakePoseScene(100, 0.0, 0.0, 1, camera);
    Rigid3d pose = Perturbed(scene.cam_from_world);
    ASSERT_TRUE(RefineAbsolutePose(AbsolutePoseRefinementOptions(), scene.is_inlier, scene.points2D,
                                   scene.points3D, scene.camera, &pose))
        << CameraModelName(model_id);
    EXPECT_LT(RotationErrorDeg(pose, scene.cam_from_world), 1e-7) << CameraModelName(model_id);
    EXPECT_LT(CenterError(pose, scene.cam_from_world), 1e-7) << CameraModelName(model_id);
    EXPECT_NEAR(pose.rotation.norm(), 1.0, 1e-12);
  }
}

// With 1 px noise on 500 inliers the refined pose is within 0.02 degrees and
// 0.02% of the scene size (5x below the RANSAC bar of the brief).
TEST(RefineAbsolutePose, OnePixelNoise) {
  for (const uint64_t seed : {2, 3, 4}) {
    const PoseScene scene = MakePoseScene(500, 0.0, 1.0, seed);
    Rigid3d pose = Perturbed(scene.cam_from_world);
    ASSERT_TRUE(RefineAbsolutePose(AbsolutePoseRefinementOptions(), scene.is_inlier, scene.points2D,
                                   scene.points3D, scene.camera, &pose));
    EXPECT_LT(RotationErrorDeg(pose, scene.cam_from_world), 0.02);
    EXPECT_LT(CenterError(pose, scene.cam_from_world), 2e-4 * scene.scene_size);
  }
}

// 20% gross outliers left in the mask: the Cauchy loss keeps the pose
// accurate, plain least squares does not.
TEST(RefineAbsolutePose, RobustLossRejectsOutliersLeftInTheMask) {
  const PoseScene scene = MakePoseScene(500, 0.2, 0.5, 5);
  const std::vector<char> all(500, 1);
  AbsolutePoseRefinementOptions options;
  Rigid3d robust = Perturbed(scene.cam_from_world);
  ASSERT_TRUE(
      RefineAbsolutePose(options, all, scene.points2D, scene.points3D, scene.camera, &robust));
  options.loss_function_type = AbsolutePoseRefinementOptions::LossFunctionType::kTrivial;
  Rigid3d plain = Perturbed(scene.cam_from_world);
  ASSERT_TRUE(
      RefineAbsolutePose(options, all, scene.points2D, scene.points3D, scene.camera, &plain));
  EXPECT_LT(RotationErrorDeg(robust, scene.cam_from_world), 0.05);
  EXPECT_GT(RotationErrorDeg(plain, scene.cam_from_world),
            5.0 * RotationErrorDeg(robust, scene.cam_from_world));
  // Huber is robust too, if less so than Cauchy.
  options.loss_function_type = AbsolutePoseRefinementOptions::LossFunctionType::kHuber;
  Rigid3d huber = Perturbed(scene.cam_from_world);
  ASSERT_TRUE(
      RefineAbsolutePose(options, all, scene.points2D, scene.points3D, scene.camera, &huber));
  EXPECT_LT(RotationErrorDeg(huber, scene.cam_from_world),
            RotationErrorDeg(plain, scene.cam_from_world));
}

TEST(RefineAbsolutePose, TooFewInliersLeavePoseUnchanged) {
  const PoseScene scene = MakePoseScene(10, 0.0, 0.0, 6);
  std::vector<char> mask(10, 0);
  mask[0] = mask[1] = 1;
  const Rigid3d start = Perturbed(scene.cam_from_world);
  Rigid3d pose = start;
  EXPECT_FALSE(RefineAbsolutePose(AbsolutePoseRefinementOptions(), mask, scene.points2D,
                                  scene.points3D, scene.camera, &pose));
  EXPECT_EQ(pose.translation, start.translation);
  EXPECT_EQ(pose.rotation.coeffs(), start.rotation.coeffs());
}

// Half of 400 observations carry a 3 px error along x (a point uncertain
// along that image direction). Unweighted, the pose follows them; with their
// x residuals weighted 0.01 (square-root information diag(0.01, 1)) it stays
// within the noise of the truth. Identity matrices give the unweighted pose.
TEST(RefineAbsolutePose, SqrtInformationDiscountsErrorsAlongItsWeakDirection) {
  PoseScene scene = MakePoseScene(400, 0.0, 0.3, 11);
  std::vector<Eigen::Matrix2d> weights(scene.points2D.size(), Eigen::Matrix2d::Identity());
  for (size_t i = 0; i < scene.points2D.size(); i += 2) {
    scene.points2D[i].x() += 3.0;
    weights[i] = Eigen::Vector2d(0.01, 1.0).asDiagonal();
  }
  AbsolutePoseRefinementOptions options;
  options.loss_function_type = AbsolutePoseRefinementOptions::LossFunctionType::kTrivial;
  Rigid3d unweighted = Perturbed(scene.cam_from_world);
  ASSERT_TRUE(RefineAbsolutePose(options, scene.is_inlier, scene.points2D, scene.points3D,
                                 scene.camera, &unweighted));
  Rigid3d weighted = Perturbed(scene.cam_from_world);
  ASSERT_TRUE(RefineAbsolutePose(options, scene.is_inlier, scene.points2D, scene.points3D,
                                 scene.camera, &weighted, &weights));
  // A shift along x is mostly a turn: 1.5 px of mean bias at f = 1000 px is
  // ~0.09 degrees, against the noise's ~0.005.
  const double unweighted_error = RotationErrorDeg(unweighted, scene.cam_from_world);
  const double weighted_error = RotationErrorDeg(weighted, scene.cam_from_world);
  EXPECT_GT(unweighted_error, 0.05);
  EXPECT_LT(weighted_error, 0.02);  // OnePixelNoise's bound

  Rigid3d identity = Perturbed(scene.cam_from_world);
  const std::vector<Eigen::Matrix2d> ones(scene.points2D.size(), Eigen::Matrix2d::Identity());
  ASSERT_TRUE(RefineAbsolutePose(options, scene.is_inlier, scene.points2D, scene.points3D,
                                 scene.camera, &identity, &ones));
  EXPECT_LT(CenterError(identity, unweighted), 1e-9 * scene.scene_size);
  const std::vector<Eigen::Matrix2d> too_few(3, Eigen::Matrix2d::Identity());
  EXPECT_THROW(RefineAbsolutePose(options, scene.is_inlier, scene.points2D, scene.points3D,
                                  scene.camera, &identity, &too_few),
               Error);
}

TEST(RefineAbsolutePose, BrokenPreconditionsThrow) {
  const PoseScene scene = MakePoseScene(10, 0.0, 0.0, 7);
  Rigid3d pose = scene.cam_from_world;
  const AbsolutePoseRefinementOptions options;
  EXPECT_THROW(RefineAbsolutePose(options, std::vector<char>(9, 1), scene.points2D, scene.points3D,
                                  scene.camera, &pose),
               Error);
  AbsolutePoseRefinementOptions bad = options;
  bad.loss_function_scale = 0.0;
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(
      RefineAbsolutePose(bad, scene.is_inlier, scene.points2D, scene.points3D, scene.camera, &pose),
      Error);
  bad = options;
  bad.max_num_iterations = 0;
  EXPECT_FALSE(bad.Check());
  Camera broken = scene.camera;
  broken.params.push_back(0.0);
  EXPECT_THROW(
      RefineAbsolutePose(options, scene.is_inlier, scene.points2D, scene.points3D, broken, &pose),
      Error);
}

}  // namespace
}  // namespace anchorloc
