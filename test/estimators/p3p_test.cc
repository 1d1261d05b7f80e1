#include "estimators/solvers/p3p.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Dense>

namespace anchorloc {
namespace {

struct P3PProblem {
  Rigid3d cam_from_world;
  std::array<Eigen::Vector3d, 3> bearings;
  std::array<Eigen::Vector3d, 3> points3D;
  double scene_size = 0.0;  // Largest distance between camera and points.
};

// Condition number of the Jacobian of the P3P distance equations at the true
// depths. Large values mean the camera is near the "danger cylinder" where the
// solution is not isolated and no solver can be accurate.
double DepthJacobianCondition(const P3PProblem& problem) {
  Eigen::Vector3d lambda;
  for (int i = 0; i < 3; ++i) {
    lambda[i] = (problem.cam_from_world * problem.points3D[i]).norm();
  }
  const auto& y = problem.bearings;
  const double b01 = y[0].dot(y[1]), b02 = y[0].dot(y[2]), b12 = y[1].dot(y[2]);
  Eigen::Matrix3d J;
  J << lambda[0] - b01 * lambda[1], lambda[1] - b01 * lambda[0], 0.0, lambda[0] - b02 * lambda[2],
      0.0, lambda[2] - b02 * lambda[0], 0.0, lambda[1] - b12 * lambda[2],
      lambda[2] - b12 * lambda[1];
  const Eigen::Vector3d singular_values = Eigen::JacobiSVD<Eigen::Matrix3d>(J).singularValues();
  return singular_values[0] / singular_values[2];
}

// A random camera looking at three points with depth in [1, 10] inside a 90
// degree field of view, the triangle not degenerate and the depth Jacobian
// conditioned better than 1e3.
P3PProblem RandomWellPosedProblem(std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> depth(1.0, 10.0);
  std::uniform_real_distribution<double> slope(-1.0, 1.0);
  while (true) {
    P3PProblem problem;
    problem.cam_from_world = Rigid3d(
        Eigen::Quaterniond(normal(*rng), normal(*rng), normal(*rng), normal(*rng)).normalized(),
        3.0 * Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng)));
    const Rigid3d world_from_cam = problem.cam_from_world.Inverse();
    std::array<Eigen::Vector3d, 3> points_in_cam;
    for (int i = 0; i < 3; ++i) {
      const double z = depth(*rng);
      points_in_cam[i] = Eigen::Vector3d(z * slope(*rng), z * slope(*rng), z);
      problem.bearings[i] = points_in_cam[i].normalized();
      problem.points3D[i] = world_from_cam * points_in_cam[i];
      problem.scene_size = std::max(problem.scene_size, points_in_cam[i].norm());
    }
    const Eigen::Vector3d d01 = points_in_cam[1] - points_in_cam[0];
    const Eigen::Vector3d d02 = points_in_cam[2] - points_in_cam[0];
    const Eigen::Vector3d d12 = points_in_cam[2] - points_in_cam[1];
    const double longest = std::max({d01.norm(), d02.norm(), d12.norm()});
    const bool fat_triangle = d01.cross(d02).norm() > 0.1 * longest * longest;
    if (fat_triangle && DepthJacobianCondition(problem) < 1e3) return problem;
  }
}

double RotationError(const Rigid3d& a, const Rigid3d& b) {
  return (a.rotation.toRotationMatrix() - b.rotation.toRotationMatrix()).cwiseAbs().maxCoeff();
}

// Largest angle (radians) between a bearing and its point seen by the pose,
// or infinity for a point behind the camera.
double MaxBearingError(const P3PProblem& problem, const Rigid3d& cam_from_world) {
  double max_error = 0.0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d in_cam = cam_from_world * problem.points3D[i];
    const double cosine = in_cam.normalized().dot(problem.bearings[i]);
    if (cosine <= 0.0) return std::numeric_limits<double>::infinity();
    max_error = std::max(max_error,
                         std::atan2(in_cam.normalized().cross(problem.bearings[i]).norm(), cosine));
  }
  return max_error;
}

TEST(SolveCubicOneRealRoot, FindsLargestOrOnlyRoot) {
  // (x - 1)(x - 2)(x - 3) = x^3 - 6x^2 + 11x - 6.
  EXPECT_NEAR(SolveCubicOneRealRoot(-6.0, 11.0, -6.0), 3.0, 1e-14);
  // x^3 + x + 1 has one real root, -0.6823278038280193.
  EXPECT_NEAR(SolveCubicOneRealRoot(0.0, 1.0, 1.0), -0.6823278038280193, 1e-15);
  // (x + 2)^3.
  EXPECT_NEAR(SolveCubicOneRealRoot(6.0, 12.0, 8.0), -2.0, 1e-5);
  // (x - 1e3)(x^2 + 1).
  EXPECT_NEAR(SolveCubicOneRealRoot(-1e3, 1.0, -1e3), 1e3, 1e-10);
}

// The brief's bar: for 1000 well-posed random problems, some solution equals
// the truth to 1e-8 (rotation matrix entries; translation relative to the
// scene size).
TEST(P3P, SolutionSetContainsTruth) {
  constexpr double kTolerance = 1e-8;
  std::mt19937_64 rng(2018);
  std::vector<Rigid3d> solutions;
  double worst = 0.0;
  for (int trial = 0; trial < 1000; ++trial) {
    const P3PProblem problem = RandomWellPosedProblem(&rng);
    const int num_solutions = P3P(problem.bearings, problem.points3D, &solutions);
    ASSERT_EQ(num_solutions, static_cast<int>(solutions.size()));
    ASSERT_GE(num_solutions, 1) << "trial " << trial;
    ASSERT_LE(num_solutions, 4) << "trial " << trial;
    double best = std::numeric_limits<double>::infinity();
    for (const Rigid3d& solution : solutions) {
      const double error = std::max(
          RotationError(solution, problem.cam_from_world),
          (solution.translation - problem.cam_from_world.translation).norm() / problem.scene_size);
      best = std::min(best, error);
    }
    EXPECT_LT(best, kTolerance) << "trial " << trial;
    worst = std::max(worst, best);
  }
  RecordProperty("worst_error", std::to_string(worst));
}

// Every returned pose, not only the true one, sees the three points along
// their bearings with positive depth, and has a proper rotation.
TEST(P3P, EverySolutionFitsTheInput) {
  std::mt19937_64 rng(7);
  std::vector<Rigid3d> solutions;
  int num_multiple = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const P3PProblem problem = RandomWellPosedProblem(&rng);
    P3P(problem.bearings, problem.points3D, &solutions);
    num_multiple += solutions.size() > 1;
    for (const Rigid3d& solution : solutions) {
      EXPECT_LT(MaxBearingError(problem, solution), 1e-9) << "trial " << trial;
      const Eigen::Matrix3d R = solution.rotation.toRotationMatrix();
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    }
  }
  // Multiple solutions are common; the test must exercise them.
  EXPECT_GT(num_multiple, 100);
}

TEST(P3P, AcceptsUnnormalizedBearings) {
  std::mt19937_64 rng(3);
  P3PProblem problem = RandomWellPosedProblem(&rng);
  for (int i = 0; i < 3; ++i) problem.bearings[i] *= 3.0 + i;
  std::vector<Rigid3d> solutions;
  P3P(problem.bearings, problem.points3D, &solutions);
  double best = std::numeric_limits<double>::infinity();
  for (const Rigid3d& solution : solutions) {
    best = std::min(best, RotationError(solution, problem.cam_from_world));
  }
  EXPECT_LT(best, 1e-8);
}

TEST(P3P, DegenerateInputGivesNoSolution) {
  std::vector<Rigid3d> solutions(2);
  const std::array<Eigen::Vector3d, 3> collinear = {
      Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(1, 0, 5), Eigen::Vector3d(2, 0, 5)};
  std::array<Eigen::Vector3d, 3> bearings;
  for (int i = 0; i < 3; ++i) bearings[i] = collinear[i].normalized();
  EXPECT_EQ(P3P(bearings, collinear, &solutions), 0);
  EXPECT_TRUE(solutions.empty());
}

// A corrupted bearing (rotated by 3 degrees) leaves no pose that fits a
// fourth point: each returned pose misses it by far more than noise would.
// The solver still answers (at most 4 poses; none where the corrupted
// distances admit no triangle), and mostly with one near the true pose: the
// corruption moves the solution, it does not remove it.
TEST(P3P, CorruptedInputGivesLargeResidual) {
  std::mt19937_64 rng(11);
  std::vector<Rigid3d> solutions;
  int num_answered = 0;    // trials with at least one pose
  int num_near_truth = 0;  // of those, with a pose within 10 degrees of the truth
  for (int trial = 0; trial < 100; ++trial) {
    P3PProblem problem = RandomWellPosedProblem(&rng);
    const Eigen::Vector3d fourth_in_cam(0.5, -0.3, 4.0);
    const Eigen::Vector3d fourth_world = problem.cam_from_world.Inverse() * fourth_in_cam;
    const Eigen::Vector3d axis = problem.bearings[0].cross(Eigen::Vector3d::UnitX()).normalized();
    problem.bearings[0] = Eigen::AngleAxisd(3.0 * M_PI / 180.0, axis) * problem.bearings[0];
    const int num_solutions = P3P(problem.bearings, problem.points3D, &solutions);
    ASSERT_EQ(num_solutions, static_cast<int>(solutions.size())) << "trial " << trial;
    EXPECT_LE(num_solutions, 4) << "trial " << trial;
    double nearest_deg = 180.0;
    for (const Rigid3d& solution : solutions) {
      const Eigen::Vector3d seen = (solution * fourth_world).normalized();
      EXPECT_GT(std::acos(std::min(1.0, seen.dot(fourth_in_cam.normalized()))), 1e-4)
          << "trial " << trial;
      nearest_deg =
          std::min(nearest_deg, solution.rotation.angularDistance(problem.cam_from_world.rotation) *
                                    180.0 / M_PI);
    }
    num_answered += num_solutions > 0 ? 1 : 0;
    num_near_truth += nearest_deg < 10.0 ? 1 : 0;
  }
  // Seed 11 gives 93 answered trials, 72 with a pose within 10 degrees (a
  // random rotation is that close with probability 5e-4); an empty answer or
  // poses unrelated to the input fail these bounds.
  EXPECT_GE(num_answered, 85);
  EXPECT_GE(num_near_truth, 60);
}

}  // namespace
}  // namespace anchorloc
