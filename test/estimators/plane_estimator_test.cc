#include "estimators/plane_estimator.h"

#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace anchorloc {
namespace {

// Points on the plane n . x = d, spread over 20 x 20 units, with Gaussian
// noise of `noise` along the normal.
std::vector<Eigen::Vector3d> PlanePoints(const Plane& plane, size_t num_points, double noise,
                                         std::mt19937_64* rng) {
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  std::normal_distribution<double> normal(0.0, noise);
  const Eigen::Vector3d u = plane.normal.unitOrthogonal();
  const Eigen::Vector3d v = plane.normal.cross(u);
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < num_points; ++i) {
    points.push_back(plane.normal * (plane.offset + (noise > 0.0 ? normal(*rng) : 0.0)) +
                     uniform(*rng) * u + uniform(*rng) * v);
  }
  return points;
}

Plane TestPlane() {
  Plane plane;
  plane.normal = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  plane.offset = 3.0;
  return plane;
}

// Noise-free points: the plane to 1e-9 (normal up to sign, offset in units).
TEST(FitPlane, RecoversAKnownPlane) {
  std::mt19937_64 rng(7);
  const Plane truth = TestPlane();
  const std::optional<Plane> fit = FitPlane(PlanePoints(truth, 10, 0.0, &rng));
  ASSERT_TRUE(fit.has_value());
  const double sign = fit->normal.dot(truth.normal) > 0.0 ? 1.0 : -1.0;
  EXPECT_LT((sign * fit->normal - truth.normal).norm(), 1e-9);
  EXPECT_NEAR(sign * fit->offset, truth.offset, 1e-9);
}

TEST(FitPlane, RefusesTooFewOrCollinearPoints) {
  EXPECT_FALSE(FitPlane({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)}).has_value());
  EXPECT_FALSE(FitPlane({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1),
                         Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3)})
                   .has_value());
}

// 60 points within 0.01 of the plane and 40 scattered over a 20-unit cube:
// LO-RANSAC (max error 0.05) keeps the 60 and the plane to 0.01.
TEST(EstimatePlaneRobust, IgnoresOutliers) {
  std::mt19937_64 rng(11);
  const Plane truth = TestPlane();
  std::vector<Eigen::Vector3d> points = PlanePoints(truth, 60, 0.01, &rng);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  for (int i = 0; i < 40; ++i) points.emplace_back(uniform(rng), uniform(rng), uniform(rng));
  RANSACOptions options;
  options.max_error = 0.05;
  const std::optional<RobustPlane> fit = EstimatePlaneRobust(points, options);
  ASSERT_TRUE(fit.has_value());
  EXPECT_GE(fit->num_inliers, 60u);
  EXPECT_LE(fit->num_inliers, 62u) << "a scattered point may fall within 0.05";
  for (size_t i = 0; i < 60; ++i) EXPECT_TRUE(fit->inlier_mask[i]) << i;
  const double sign = fit->plane.normal.dot(truth.normal) > 0.0 ? 1.0 : -1.0;
  EXPECT_LT((sign * fit->plane.normal - truth.normal).norm(), 0.01);
  EXPECT_NEAR(sign * fit->plane.offset, truth.offset, 0.01);
}

}  // namespace
}  // namespace anchorloc
