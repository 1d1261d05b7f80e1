#include "geometry/epipolar.h"

#include <random>

#include <gtest/gtest.h>
#include <Eigen/SVD>

namespace anchorloc {
namespace {

Rigid3d RandomPose(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Quaterniond rotation =
      Eigen::Quaterniond(1.0, 0.1 * normal(*rng), 0.1 * normal(*rng), 0.1 * normal(*rng))
          .normalized();
  return Rigid3d(rotation, Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)));
}

Eigen::Matrix3d Calibration(double focal_x, double focal_y, double cx, double cy) {
  Eigen::Matrix3d calibration;
  calibration << focal_x, 0.0, cx, 0.0, focal_y, cy, 0.0, 0.0, 1.0;
  return calibration;
}

Eigen::Vector2d Project(const Eigen::Matrix3d& calibration, const Rigid3d& cam_from_world,
                        const Eigen::Vector3d& point) {
  return (calibration * (cam_from_world * point)).hnormalized();
}

TEST(CrossProductMatrix, EqualsCrossProduct) {
  const Eigen::Vector3d v(1.0, -2.0, 3.5);
  const Eigen::Vector3d w(0.3, 4.0, -1.0);
  EXPECT_LT((CrossProductMatrix(v) * w - v.cross(w)).norm(), 1e-14);
}

// For random pose pairs, true projections have zero Sampson error, E has
// two equal singular values and a zero one, and F maps epipoles to zero.
TEST(Epipolar, TrueCorrespondencesHaveZeroSampsonError) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> depth(2.0, 10.0);
  std::uniform_real_distribution<double> image(-0.5, 0.5);
  const Eigen::Matrix3d calibration1 = Calibration(800.0, 810.0, 320.0, 240.0);
  const Eigen::Matrix3d calibration2 = Calibration(1200.0, 1190.0, 640.0, 360.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3d cam1_from_world = RandomPose(&rng);
    Rigid3d cam2_from_cam1 = RandomPose(&rng);
    const Rigid3d cam2_from_world = cam2_from_cam1 * cam1_from_world;
    const Eigen::Matrix3d essential = EssentialMatrixFromPoses(cam1_from_world, cam2_from_world);
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(essential);
    const Eigen::Vector3d singular = svd.singularValues();
    const double scale = cam2_from_cam1.translation.norm();
    EXPECT_NEAR(singular(0), scale, 1e-12 * scale);
    EXPECT_NEAR(singular(1), scale, 1e-12 * scale);
    EXPECT_NEAR(singular(2), 0.0, 1e-12 * scale);

    const Eigen::Matrix3d fundamental =
        FundamentalFromEssential(essential, calibration1, calibration2);
    const Eigen::Vector3d center2_in_cam1 = ProjectionCenter(cam2_from_cam1);
    EXPECT_LT((fundamental * (calibration1 * center2_in_cam1)).norm(),
              1e-10 * fundamental.norm() * (calibration1 * center2_in_cam1).norm());

    const Rigid3d world_from_cam1 = cam1_from_world.Inverse();
    int num_checked = 0;
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d point =
          world_from_cam1 * (depth(rng) * Eigen::Vector3d(image(rng), image(rng), 1.0));
      if ((cam2_from_world * point).z() <= 0.1) {
        continue;
      }
      const Eigen::Vector2d x1 = Project(calibration1, cam1_from_world, point);
      const Eigen::Vector2d x2 = Project(calibration2, cam2_from_world, point);
      // Sampson error below 1e-6 pixels (squared: 1e-12).
      EXPECT_LT(SampsonSquaredError(fundamental, x1, x2), 1e-12);
      ++num_checked;
      // Moving x2 by 3 px off its epipolar line: the error is clearly > 0
      // (1e-3 px, far above the 1e-6 px of true pairs) and, being a
      // first-order geometric error that both images share, at most 3 px.
      const Eigen::Vector3d line2 = fundamental * x1.homogeneous();
      const Eigen::Vector2d normal2 = line2.head<2>().normalized();
      const double moved = std::sqrt(SampsonSquaredError(fundamental, x1, x2 + 3.0 * normal2));
      EXPECT_GT(moved, 1e-3);
      EXPECT_LE(moved, 3.0 + 1e-6);
    }
    EXPECT_GT(num_checked, 10);
  }
}

TEST(Epipolar, ZeroFundamentalGivesZeroError) {
  EXPECT_EQ(
      SampsonSquaredError(Eigen::Matrix3d::Zero(), Eigen::Vector2d(1, 2), Eigen::Vector2d(3, 4)),
      0.0);
}

}  // namespace
}  // namespace anchorloc
