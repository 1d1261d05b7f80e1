#include "estimators/similarity_transform.h"

#include <random>

#include <gtest/gtest.h>

namespace anchorloc {
namespace {

Sim3d RandomSim3d(std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> log_scale(-1.5, 1.5);
  return Sim3d(
      std::exp(log_scale(*rng)),
      Eigen::Quaterniond(normal(*rng), normal(*rng), normal(*rng), normal(*rng)).normalized(),
      5.0 * Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)));
}

std::vector<Eigen::Vector3d> RandomPoints(size_t num_points, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < num_points; ++i) {
    points.emplace_back(uniform(*rng), uniform(*rng), uniform(*rng));
  }
  return points;
}

std::vector<Eigen::Vector3d> Transform(const Sim3d& dst_from_src,
                                       const std::vector<Eigen::Vector3d>& src) {
  std::vector<Eigen::Vector3d> dst;
  for (const auto& point : src) dst.push_back(dst_from_src * point);
  return dst;
}

// The brief's bar: a known similarity is recovered to 1e-9 (scale, rotation
// angle in radians, translation in dst units) from noise-free points.
TEST(EstimateSimilarityTransform, RecoversKnownSimilarity) {
  constexpr double kTolerance = 1e-9;
  std::mt19937_64 rng(1991);
  for (int trial = 0; trial < 100; ++trial) {
    const Sim3d truth = RandomSim3d(&rng);
    const auto src = RandomPoints(3 + trial % 20, &rng);
    const auto estimate = EstimateSimilarityTransform(src, Transform(truth, src));
    ASSERT_TRUE(estimate.has_value()) << "trial " << trial;
    EXPECT_NEAR(estimate->scale, truth.scale, kTolerance * truth.scale);
    EXPECT_LT(estimate->rotation.angularDistance(truth.rotation), kTolerance);
    EXPECT_LT((estimate->translation - truth.translation).norm(), kTolerance);
  }
}

TEST(EstimateRigidTransform, RecoversKnownRigidTransform) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    Sim3d truth = RandomSim3d(&rng);
    truth.scale = 1.0;
    const auto src = RandomPoints(10, &rng);
    const auto estimate = EstimateRigidTransform(src, Transform(truth, src));
    ASSERT_TRUE(estimate.has_value());
    EXPECT_LT(estimate->rotation.angularDistance(truth.rotation), 1e-9);
    EXPECT_LT((estimate->translation - truth.translation).norm(), 1e-9);
  }
}

// Scaled data fitted rigidly: the rotation is still right, the scale is not
// absorbed anywhere (residuals remain).
TEST(EstimateRigidTransform, KeepsUnitScale) {
  std::mt19937_64 rng(8);
  Sim3d truth = RandomSim3d(&rng);
  truth.scale = 2.0;
  const auto src = RandomPoints(30, &rng);
  const auto dst = Transform(truth, src);
  const auto rigid = EstimateRigidTransform(src, dst);
  ASSERT_TRUE(rigid.has_value());
  EXPECT_LT(rigid->rotation.angularDistance(truth.rotation), 1e-9);
  std::vector<double> residuals;
  RigidTransformEstimator::Residuals(src, dst, *rigid, &residuals);
  EXPECT_GT(*std::max_element(residuals.begin(), residuals.end()), 1.0);
}

// A mirror image has no proper-rotation fit; Umeyama's S still yields a
// rotation with determinant +1.
TEST(EstimateSimilarityTransform, ReflectionGivesProperRotation) {
  std::mt19937_64 rng(9);
  const auto src = RandomPoints(20, &rng);
  std::vector<Eigen::Vector3d> mirrored;
  for (const auto& p : src) mirrored.emplace_back(-p.x(), p.y(), p.z());
  const auto estimate = EstimateSimilarityTransform(src, mirrored);
  ASSERT_TRUE(estimate.has_value());
  EXPECT_NEAR(estimate->rotation.toRotationMatrix().determinant(), 1.0, 1e-12);
}

TEST(EstimateSimilarityTransform, DegenerateInputGivesNothing) {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_FALSE(EstimateSimilarityTransform(two, two).has_value());
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {-3, -3, -3}};
  EXPECT_FALSE(EstimateSimilarityTransform(collinear, collinear).has_value());
  const std::vector<Eigen::Vector3d> coincident(5, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(EstimateRigidTransform(coincident, coincident).has_value());
  EXPECT_THROW(EstimateSimilarityTransform(two, collinear), Error);
  EXPECT_THROW(EstimateRigidTransform(two, collinear), Error);
}

// Inside LO-RANSAC with 50% gross outliers on noise-free data: exactly the
// true inlier set and the similarity to 1e-9.
TEST(EstimateSimilarityTransformRobust, HalfOutliersGiveExactInlierSet) {
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const Sim3d truth = RandomSim3d(&rng);
  const auto src = RandomPoints(200, &rng);
  auto dst = Transform(truth, src);
  std::vector<char> is_inlier(200, 1);
  for (size_t i = 100; i < 200; ++i) {
    Eigen::Vector3d offset(uniform(rng), uniform(rng), uniform(rng));
    dst[i] += (1.0 + 5.0 * truth.scale) * offset.normalized();
    is_inlier[i] = 0;
  }
  RANSACOptions options;
  options.max_error = 1e-6;
  const auto result = EstimateSimilarityTransformRobust(options, src, dst);
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(result->inlier_mask, is_inlier);
  EXPECT_EQ(result->num_inliers, 100u);
  EXPECT_NEAR(result->dst_from_src.scale, truth.scale, 1e-9 * truth.scale);
  EXPECT_LT(result->dst_from_src.rotation.angularDistance(truth.rotation), 1e-9);
  EXPECT_LT((result->dst_from_src.translation - truth.translation).norm(), 1e-9);

  const auto rigid_result = EstimateRigidTransformRobust(
      options, src, Transform(Sim3d(1.0, truth.rotation, truth.translation), src));
  ASSERT_TRUE(rigid_result.has_value());
  EXPECT_EQ(rigid_result->num_inliers, 200u);
}

TEST(EstimateSimilarityTransformRobust, BrokenPreconditionsThrow) {
  std::mt19937_64 rng(11);
  const auto src = RandomPoints(10, &rng);
  RANSACOptions options;  // max_error = 0 is invalid.
  EXPECT_THROW(EstimateSimilarityTransformRobust(options, src, src), Error);
  options.max_error = 0.1;
  EXPECT_THROW(EstimateRigidTransformRobust(options, src, RandomPoints(9, &rng)), Error);
}

}  // namespace
}  // namespace anchorloc
