#include "estimators/pure_rotation.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "estimators/pose_test_scene.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// A camera (f = 1000 px, 1920 x 1080) turned by `rotation` and moved by
// `translation` (cam2_from_cam1), seeing points at depths [1, 3] of view 1;
// pixels get Gaussian noise of 0.5 px, and every 4th pair of view 2 is
// replaced by a random pixel at least 50 px off (25% outliers).
struct TurnScene {
  Camera camera = test::DefaultPoseSceneCamera();
  std::vector<Eigen::Vector2d> points1, points2;
  std::vector<char> is_inlier;
};

TurnScene MakeTurnScene(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation,
                        size_t num_points, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 0.5);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  TurnScene scene;
  while (scene.points1.size() < num_points) {
    const Eigen::Vector2d pixel(1920.0 * uniform(rng), 1080.0 * uniform(rng));
    const Eigen::Vector3d in_cam1 =
        (1.0 + 2.0 * uniform(rng)) * scene.camera.CamFromImg(pixel).homogeneous();
    const Eigen::Vector3d in_cam2 = rotation * in_cam1 + translation;
    const Eigen::Vector2d pixel2 = scene.camera.ImgFromCam(in_cam2);
    if (in_cam2.z() < 0.5 || pixel2.x() < 0 || pixel2.x() > 1920 || pixel2.y() < 0 ||
        pixel2.y() > 1080) {
      continue;
    }
    const bool inlier = scene.points1.size() % 4 != 3;
    scene.points1.push_back(pixel + Eigen::Vector2d(normal(rng), normal(rng)));
    Eigen::Vector2d observed = pixel2 + Eigen::Vector2d(normal(rng), normal(rng));
    while (!inlier && (observed - pixel2).norm() < 50.0) {
      observed = Eigen::Vector2d(1920.0 * uniform(rng), 1080.0 * uniform(rng));
    }
    scene.points2.push_back(observed);
    scene.is_inlier.push_back(inlier ? 1 : 0);
  }
  return scene;
}

Eigen::Matrix3d Turn() {
  return Eigen::AngleAxisd(0.09, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
}

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

TEST(RotationKabschEstimator, TwoBearingsGiveTheRotationAndParallelOnesNone) {
  const Eigen::Matrix3d rotation = Turn();
  const std::vector<Eigen::Vector3d> x = {Eigen::Vector3d(0.1, 0.2, 1).normalized(),
                                          Eigen::Vector3d(-0.4, 0.1, 1).normalized()};
  const std::vector<Eigen::Vector3d> y = {rotation * x[0], rotation * x[1]};
  std::vector<Eigen::Matrix3d> models;
  RotationKabschEstimator::Estimate(x, y, &models);
  ASSERT_EQ(models.size(), 1u);
  EXPECT_LT(AngleDeg(models[0], rotation), 1e-9);
  EXPECT_NEAR(models[0].determinant(), 1.0, 1e-12);
  RotationKabschEstimator::Estimate({x[0], x[0]}, {y[0], y[0]}, &models);
  EXPECT_TRUE(models.empty());
}

TEST(EstimatePureRotation, FindsATurnAmongOutliersAndRefusesAMove) {
  PureRotationOptions options;
  options.min_inlier_share = 0.6;  // the scene has 25% outliers
  const TurnScene turn = MakeTurnScene(Turn(), Eigen::Vector3d::Zero(), 200, 3);
  const std::optional<PureRotationResult> result =
      EstimatePureRotation(options, turn.camera, turn.camera, turn.points1, turn.points2);
  ASSERT_TRUE(result.has_value());
  EXPECT_LT(AngleDeg(result->cam2_from_cam1, Turn()), 0.05);  // 0.5 px noise
  size_t num_true = 0, num_false = 0;
  for (size_t i = 0; i < turn.is_inlier.size(); ++i) {
    if (!result->inlier_mask[i]) continue;
    (turn.is_inlier[i] ? num_true : num_false) += 1;
  }
  EXPECT_GE(num_true, 145u);  // of 150 (3 px against 0.5 px noise)
  EXPECT_EQ(num_false, 0u);
  EXPECT_EQ(result->num_inliers, num_true);

  // The same turn and a step of a tenth of the nearest depth: points at
  // depths 1 to 3 shift against each other by tens of pixels, and no rotation
  // fits the share.
  const TurnScene move = MakeTurnScene(Turn(), Eigen::Vector3d(0.1, 0.0, 0.0), 200, 3);
  EXPECT_FALSE(EstimatePureRotation(options, move.camera, move.camera, move.points1, move.points2));

  // Too few pairs, and pairs of differing counts.
  const std::vector<Eigen::Vector2d> few(turn.points1.begin(), turn.points1.begin() + 11);
  EXPECT_FALSE(EstimatePureRotation(options, turn.camera, turn.camera, few, few));
  EXPECT_THROW(EstimatePureRotation(options, turn.camera, turn.camera, few, turn.points2), Error);
}

}  // namespace
}  // namespace anchorloc
