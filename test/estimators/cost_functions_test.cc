#include "estimators/cost_functions.h"

#include <cmath>
#include <memory>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "scene/camera.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Autodiff Jacobians of the variable-pose cost against central differences,
// and the constant-pose cost against the variable one, for OPENCV.
TEST(CostFunctionTest, JacobiansMatchFiniteDifferences) {
  const Eigen::Quaterniond rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const Rigid3d cam_from_world(rotation, Eigen::Vector3d(0.1, -0.2, 4.0));
  const Eigen::Vector3d point3D(0.5, -0.3, 1.0);
  std::vector<double> params = {820.0, 815.0, 515.0, 380.0, 0.01, -0.005, 0.0005, -0.0003};
  Camera camera;
  camera.model_id = CameraModelId::kOpenCV;
  camera.params = params;
  const Eigen::Vector2d observed =
      camera.ImgFromCam(cam_from_world * point3D) + Eigen::Vector2d(1.5, -0.5);

  std::unique_ptr<ceres::CostFunction> cost(
      CreateReprojectionErrorCostFunction(CameraModelId::kOpenCV, observed));
  std::vector<std::vector<double>> blocks = {
      {rotation.x(), rotation.y(), rotation.z(), rotation.w()},
      {cam_from_world.translation.x(), cam_from_world.translation.y(),
       cam_from_world.translation.z()},
      {point3D.x(), point3D.y(), point3D.z()},
      params};
  auto evaluate = [&](std::vector<std::vector<double>>& values, double* residuals,
                      double** jacobians) {
    std::vector<double*> pointers;
    for (auto& block : values) pointers.push_back(block.data());
    return cost->Evaluate(pointers.data(), residuals, jacobians);
  };
  double residuals[2];
  std::vector<std::vector<double>> jacobians;
  std::vector<double*> jacobian_pointers;
  for (const auto& block : blocks) jacobians.emplace_back(2 * block.size());
  for (auto& jacobian : jacobians) jacobian_pointers.push_back(jacobian.data());
  ASSERT_TRUE(evaluate(blocks, residuals, jacobian_pointers.data()));
  // At the truth plus a (1.5, -0.5) px offset, the residual is that offset.
  EXPECT_NEAR(residuals[0], -1.5, 1e-9);
  EXPECT_NEAR(residuals[1], 0.5, 1e-9);

  for (size_t b = 0; b < blocks.size(); ++b) {
    for (size_t k = 0; k < blocks[b].size(); ++k) {
      const double step = 1e-6 * std::max(1.0, std::abs(blocks[b][k]));
      auto plus = blocks;
      auto minus = blocks;
      plus[b][k] += step;
      minus[b][k] -= step;
      double r_plus[2], r_minus[2];
      ASSERT_TRUE(evaluate(plus, r_plus, nullptr));
      ASSERT_TRUE(evaluate(minus, r_minus, nullptr));
      for (int r = 0; r < 2; ++r) {
        const double numeric = (r_plus[r] - r_minus[r]) / (2.0 * step);
        const double analytic = jacobians[b][r * blocks[b].size() + k];
        // Central differences are accurate to ~1e-6 relative here.
        EXPECT_NEAR(analytic, numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
            << "block " << b << " param " << k << " residual " << r;
      }
    }
  }

  std::unique_ptr<ceres::CostFunction> constant_pose_cost(
      CreateReprojectionErrorConstantPoseCostFunction(CameraModelId::kOpenCV, cam_from_world,
                                                      observed));
  double constant_residuals[2];
  double* constant_blocks[] = {blocks[2].data(), blocks[3].data()};
  ASSERT_TRUE(constant_pose_cost->Evaluate(constant_blocks, constant_residuals, nullptr));
  EXPECT_NEAR(constant_residuals[0], residuals[0], 1e-9);
  EXPECT_NEAR(constant_residuals[1], residuals[1], 1e-9);
  EXPECT_EQ(constant_pose_cost->parameter_block_sizes(), (std::vector<int32_t>{3, 8}));
  EXPECT_THROW(CreateReprojectionErrorCostFunction(CameraModelId::kFOV, observed), Error);
}

}  // namespace
}  // namespace anchorloc
