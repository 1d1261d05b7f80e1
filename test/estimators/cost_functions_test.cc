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

// The reprojection error as an automatically differentiated functor over
// every block: the reference the analytic Jacobians are checked against.
template <typename CameraModel>
struct AutoDiffReprojectionError {
  template <typename T>
  bool operator()(const T* const rotation_coeffs, const T* const translation,
                  const T* const point3D, const T* const camera_params, T* residuals) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(rotation_coeffs);
    const Eigen::Matrix<T, 3, 1> point_in_cam =
        rotation * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(point3D) +
        Eigen::Map<const Eigen::Matrix<T, 3, 1>>(translation);
    CameraModel::ImgFromCam(camera_params, point_in_cam[0], point_in_cam[1], point_in_cam[2],
                            &residuals[0], &residuals[1]);
    residuals[0] -= T(observed.x());
    residuals[1] -= T(observed.y());
    return true;
  }
  Eigen::Vector2d observed;
};

// Parameters that project sensibly for any model: focal lengths 800 px,
// principal point (320, 240), small distortion coefficients of both signs.
template <typename CameraModel>
std::vector<double> TestCameraParams() {
  std::vector<double> params(CameraModel::kNumParams, 0.0);
  for (size_t i = 0; i < CameraModel::kExtraParamsIdxs.size(); ++i) {
    params[CameraModel::kExtraParamsIdxs[i]] = (i % 2 == 0 ? 0.02 : -0.01) / (1.0 + i);
  }
  for (const size_t idx : CameraModel::kFocalLengthIdxs) params[idx] = 800.0;
  params[CameraModel::kPrincipalPointIdxs[0]] = 320.0;
  params[CameraModel::kPrincipalPointIdxs[1]] = 240.0;
  return params;
}

// For every templated model: residuals equal to the autodiff functor's, all
// four Jacobians within 1e-9 relative of its, a Jacobian left out (a
// constant block) changing nothing else, and the constant-pose cost agreeing
// with the variable one on the point and intrinsics. The quaternion is a
// little off the unit sphere, as between manifold steps the Jacobian is taken
// of the expression as written.
TEST(CostFunctionTest, AnalyticJacobiansMatchAutomaticDifferentiation) {
  size_t num_models = 0;
  for (const CameraModelId model_id :
       {CameraModelId::kSimplePinhole, CameraModelId::kPinhole, CameraModelId::kSimpleRadial,
        CameraModelId::kRadial, CameraModelId::kOpenCV, CameraModelId::kOpenCVFisheye,
        CameraModelId::kFullOpenCV, CameraModelId::kSimpleRadialFisheye,
        CameraModelId::kRadialFisheye}) {
    VisitCameraModel(model_id, [&](auto model) {
      using CameraModel = decltype(model);
      constexpr int kNumParams = static_cast<int>(CameraModel::kNumParams);
      SCOPED_TRACE(CameraModel::kName);
      ++num_models;
      const Eigen::Quaterniond rotation(
          Eigen::AngleAxisd(0.4, Eigen::Vector3d(-1, 2, 0.5).normalized()));
      std::vector<std::vector<double>> blocks = {
          {1.001 * rotation.x(), 1.001 * rotation.y(), 1.001 * rotation.z(), 1.001 * rotation.w()},
          {0.2, -0.1, 3.0},
          {0.4, 0.3, 1.5},
          TestCameraParams<CameraModel>()};
      const Eigen::Vector2d observed(350.0, 260.0);
      std::unique_ptr<ceres::CostFunction> analytic(
          CreateReprojectionErrorCostFunction(model_id, observed));
      ceres::AutoDiffCostFunction<AutoDiffReprojectionError<CameraModel>, 2, 4, 3, 3, kNumParams>
          reference(new AutoDiffReprojectionError<CameraModel>{observed});
      std::vector<double*> values;
      for (auto& block : blocks) values.push_back(block.data());
      auto jacobian_storage = [&] {
        std::vector<std::vector<double>> storage;
        for (const auto& block : blocks) storage.emplace_back(2 * block.size(), -7.0);
        return storage;
      };
      auto pointers = [](std::vector<std::vector<double>>& storage) {
        std::vector<double*> result;
        for (auto& jacobian : storage) result.push_back(jacobian.data());
        return result;
      };
      std::vector<std::vector<double>> expected = jacobian_storage();
      std::vector<std::vector<double>> actual = jacobian_storage();
      double expected_residuals[2], actual_residuals[2];
      ASSERT_TRUE(reference.Evaluate(values.data(), expected_residuals, pointers(expected).data()));
      ASSERT_TRUE(analytic->Evaluate(values.data(), actual_residuals, pointers(actual).data()));
      for (int r = 0; r < 2; ++r) EXPECT_NEAR(actual_residuals[r], expected_residuals[r], 1e-9);
      for (size_t b = 0; b < blocks.size(); ++b) {
        for (size_t k = 0; k < expected[b].size(); ++k) {
          EXPECT_NEAR(actual[b][k], expected[b][k], 1e-9 * std::max(1.0, std::abs(expected[b][k])))
              << "block " << b << " entry " << k;
        }
      }

      // Constant rotation and intrinsics: Ceres passes no Jacobian for them.
      std::vector<std::vector<double>> partial = jacobian_storage();
      std::vector<double*> partial_pointers = pointers(partial);
      partial_pointers[0] = nullptr;
      partial_pointers[3] = nullptr;
      ASSERT_TRUE(analytic->Evaluate(values.data(), actual_residuals, partial_pointers.data()));
      EXPECT_EQ(partial[1], actual[1]);
      EXPECT_EQ(partial[2], actual[2]);
      EXPECT_EQ(partial[0], std::vector<double>(8, -7.0));  // untouched

      // The constant-pose cost at the same (normalized) pose.
      const Eigen::Quaterniond unit =
          Eigen::Map<const Eigen::Quaterniond>(blocks[0].data()).normalized();
      blocks[0] = {unit.x(), unit.y(), unit.z(), unit.w()};
      ASSERT_TRUE(reference.Evaluate(values.data(), expected_residuals, pointers(expected).data()));
      const Rigid3d cam_from_world(unit, Eigen::Vector3d(0.2, -0.1, 3.0));
      std::unique_ptr<ceres::CostFunction> constant_pose(
          CreateReprojectionErrorConstantPoseCostFunction(model_id, cam_from_world, observed));
      std::vector<double*> constant_values = {blocks[2].data(), blocks[3].data()};
      std::vector<double*> constant_jacobians = {actual[2].data(), actual[3].data()};
      ASSERT_TRUE(constant_pose->Evaluate(constant_values.data(), actual_residuals,
                                          constant_jacobians.data()));
      for (int r = 0; r < 2; ++r) EXPECT_NEAR(actual_residuals[r], expected_residuals[r], 1e-9);
      for (size_t b = 2; b < 4; ++b) {
        for (size_t k = 0; k < expected[b].size(); ++k) {
          EXPECT_NEAR(actual[b][k], expected[b][k], 1e-9 * std::max(1.0, std::abs(expected[b][k])))
              << "block " << b << " entry " << k;
        }
      }
    });
  }
  EXPECT_EQ(num_models, 9u);
}

// A keypoint's inverse sigma multiplies the residual and every Jacobian of
// both costs (to 1e-12 relative), the whitening the adjustments rely on.
TEST(CostFunctionTest, InverseSigmaScalesTheResidualAndEveryJacobian) {
  constexpr double kInverseSigma = 0.4;
  const Eigen::Quaterniond rotation(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, -1, 2).normalized()));
  const Rigid3d cam_from_world(rotation, Eigen::Vector3d(0.1, 0.2, 2.5));
  std::vector<std::vector<double>> blocks = {
      {rotation.x(), rotation.y(), rotation.z(), rotation.w()},
      {0.1, 0.2, 2.5},
      {0.3, -0.2, 1.2},
      {800.0, 790.0, 320.0, 240.0, 0.02, -0.01, 0.001, -0.0005}};
  const Eigen::Vector2d observed(400.0, 150.0);
  // Residuals then Jacobians of `cost` at the given blocks, flattened.
  auto evaluate = [](const ceres::CostFunction& cost, std::vector<std::vector<double>*> inputs) {
    std::vector<double*> values;
    std::vector<std::vector<double>> jacobians;
    for (std::vector<double>* block : inputs) {
      values.push_back(block->data());
      jacobians.emplace_back(2 * block->size());
    }
    std::vector<double*> pointers;
    for (auto& jacobian : jacobians) pointers.push_back(jacobian.data());
    std::vector<double> result(2);
    EXPECT_TRUE(cost.Evaluate(values.data(), result.data(), pointers.data()));
    for (const auto& jacobian : jacobians)
      result.insert(result.end(), jacobian.begin(), jacobian.end());
    return result;
  };
  auto expect_scaled = [](const std::vector<double>& weighted, const std::vector<double>& plain) {
    ASSERT_EQ(weighted.size(), plain.size());
    for (size_t k = 0; k < plain.size(); ++k) {
      EXPECT_NEAR(weighted[k], kInverseSigma * plain[k], 1e-12 * std::max(1.0, std::abs(plain[k])))
          << "entry " << k;
    }
  };
  std::vector<std::vector<double>*> all = {&blocks[0], &blocks[1], &blocks[2], &blocks[3]};
  const std::unique_ptr<ceres::CostFunction> plain(
      CreateReprojectionErrorCostFunction(CameraModelId::kOpenCV, observed));
  const std::unique_ptr<ceres::CostFunction> weighted(
      CreateReprojectionErrorCostFunction(CameraModelId::kOpenCV, observed, kInverseSigma));
  expect_scaled(evaluate(*weighted, all), evaluate(*plain, all));
  std::vector<std::vector<double>*> point_and_camera = {&blocks[2], &blocks[3]};
  const std::unique_ptr<ceres::CostFunction> plain_constant(
      CreateReprojectionErrorConstantPoseCostFunction(CameraModelId::kOpenCV, cam_from_world,
                                                      observed));
  const std::unique_ptr<ceres::CostFunction> weighted_constant(
      CreateReprojectionErrorConstantPoseCostFunction(CameraModelId::kOpenCV, cam_from_world,
                                                      observed, kInverseSigma));
  expect_scaled(evaluate(*weighted_constant, point_and_camera),
                evaluate(*plain_constant, point_and_camera));
}

// Jacobians of the variable-pose cost against central differences,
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
