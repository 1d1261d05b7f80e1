#include "geometry/sim3.h"

#include <random>

#include <gtest/gtest.h>

namespace anchorloc {
namespace {

// Points and translations are O(1..10); double arithmetic keeps errors far
// below this.
constexpr double kTolerance = 1e-11;

Sim3d RandomSim3d(std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> log_scale(-2.0, 2.0);
  const Eigen::Quaterniond rotation =
      Eigen::Quaterniond(normal(*rng), normal(*rng), normal(*rng), normal(*rng)).normalized();
  return Sim3d(std::exp(log_scale(*rng)), rotation,
               Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)));
}

TEST(Sim3d, DefaultIsIdentity) {
  const Sim3d identity;
  const Eigen::Vector3d point(1.0, -2.0, 3.0);
  EXPECT_EQ(identity * point, point);
}

TEST(Sim3d, MapsPointsLikeItsMatrix) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 100; ++i) {
    const Sim3d b_from_a = RandomSim3d(&rng);
    const Eigen::Vector3d point(0.1 * i, 2.0, -1.0);
    EXPECT_LT((b_from_a * point - b_from_a.ToMatrix() * point.homogeneous()).norm(), kTolerance);
    EXPECT_NEAR(b_from_a.ToMatrix().leftCols<3>().determinant(), std::pow(b_from_a.scale, 3),
                kTolerance);
  }
}

TEST(Sim3d, InverseUndoesTheTransform) {
  std::mt19937_64 rng(12);
  for (int i = 0; i < 100; ++i) {
    const Sim3d b_from_a = RandomSim3d(&rng);
    const Eigen::Vector3d point(1.0, 0.5 * i, 3.0);
    EXPECT_LT((b_from_a.Inverse() * (b_from_a * point) - point).norm(), kTolerance);
    EXPECT_LT((b_from_a * (b_from_a.Inverse() * point) - point).norm(), kTolerance);
    EXPECT_NEAR(b_from_a.Inverse().scale * b_from_a.scale, 1.0, kTolerance);
  }
}

TEST(Sim3d, CompositionAppliesRightThenLeft) {
  std::mt19937_64 rng(13);
  for (int i = 0; i < 100; ++i) {
    const Sim3d b_from_a = RandomSim3d(&rng);
    const Sim3d c_from_b = RandomSim3d(&rng);
    const Eigen::Vector3d point(-1.0, 2.0, 0.2 * i);
    const Eigen::Vector3d expected = c_from_b * (b_from_a * point);
    EXPECT_LT(((c_from_b * b_from_a) * point - expected).norm(),
              kTolerance * (1.0 + expected.norm()));
  }
}

TEST(Sim3d, FromRigidHasUnitScaleAndSameAction) {
  const Rigid3d rigid(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY())),
                      Eigen::Vector3d(1.0, 2.0, 3.0));
  const Sim3d sim(rigid);
  EXPECT_EQ(sim.scale, 1.0);
  const Eigen::Vector3d point(4.0, -5.0, 6.0);
  EXPECT_LT((sim * point - rigid * point).norm(), kTolerance);
}

TEST(Sim3d, TransformCamFromWorldKeepsProjections) {
  std::mt19937_64 rng(14);
  for (int i = 0; i < 100; ++i) {
    const Sim3d new_from_old = RandomSim3d(&rng);
    const Rigid3d cam_from_old(RandomSim3d(&rng).rotation, Eigen::Vector3d(0.1 * i, -1.0, 2.0));
    const Rigid3d cam_from_new = TransformCamFromWorld(new_from_old, cam_from_old);
    const Eigen::Vector3d point_in_old(1.0, 2.0, 3.0);
    const Eigen::Vector3d expected = new_from_old.scale * (cam_from_old * point_in_old);
    EXPECT_LT((cam_from_new * (new_from_old * point_in_old) - expected).norm(),
              kTolerance * (1.0 + expected.norm()));
    // The camera centre moves with the world.
    EXPECT_LT(
        (ProjectionCenter(cam_from_new) - new_from_old * ProjectionCenter(cam_from_old)).norm(),
        kTolerance * (1.0 + ProjectionCenter(cam_from_new).norm()));
  }
}

}  // namespace
}  // namespace anchorloc
