#include "geometry/rigid3.h"

#include <random>

#include <gtest/gtest.h>

namespace anchorloc {
namespace {

constexpr double kTolerance = 1e-12;

Rigid3d RandomRigid3d(std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Quaterniond rotation =
      Eigen::Quaterniond(normal(*rng), normal(*rng), normal(*rng), normal(*rng)).normalized();
  return Rigid3d(rotation, Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)));
}

TEST(Rigid3d, MapsPointsLikeItsMatrix) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d b_from_a = RandomRigid3d(&rng);
    const Eigen::Vector3d point(0.3 * i, -1.0, 2.0);
    EXPECT_LT((b_from_a * point - b_from_a.ToMatrix() * point.homogeneous()).norm(), kTolerance);
  }
}

TEST(Rigid3d, InverseAndCompositionAreConsistent) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d b_from_a = RandomRigid3d(&rng);
    const Rigid3d c_from_b = RandomRigid3d(&rng);
    const Eigen::Vector3d point(1.0, 2.0 * i, -3.0);
    EXPECT_LT((b_from_a.Inverse() * (b_from_a * point) - point).norm(), kTolerance);
    EXPECT_LT(((c_from_b * b_from_a) * point - c_from_b * (b_from_a * point)).norm(), kTolerance);
  }
}

TEST(Rigid3d, ProjectionCenterMapsToCameraOrigin) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d cam_from_world = RandomRigid3d(&rng);
    EXPECT_LT((cam_from_world * ProjectionCenter(cam_from_world)).norm(), kTolerance);
  }
}

}  // namespace
}  // namespace anchorloc
