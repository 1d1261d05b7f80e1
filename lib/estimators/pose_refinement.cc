#include "estimators/pose_refinement.h"

#include <array>
#include <cmath>
#include <memory>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <glog/logging.h>
#include <Eigen/Geometry>

#include "estimators/cost_functions.h"
#include "scene/camera_models_impl.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// Pixel residual of one fixed 3D point under a variable pose, times a 2x2
// square-root information matrix. Parameter blocks: rotation (4, Eigen x, y,
// z, w) and translation (3). Intrinsics are copied into the functor, so they
// cannot change.
template <typename CameraModel>
class PoseReprojectionCostFunctor {
 public:
  PoseReprojectionCostFunctor(const Eigen::Vector2d& point2D, const Eigen::Vector3d& point3D,
                              const std::vector<double>& camera_params,
                              const Eigen::Matrix2d& sqrt_information)
      : point2D_(point2D), point3D_(point3D), sqrt_information_(sqrt_information) {
    CHECK_EQ(camera_params.size(), CameraModel::kNumParams);
    std::copy(camera_params.begin(), camera_params.end(), camera_params_.begin());
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& point2D, const Eigen::Vector3d& point3D,
                                     const std::vector<double>& camera_params,
                                     const Eigen::Matrix2d& sqrt_information) {
    return new ceres::AutoDiffCostFunction<PoseReprojectionCostFunctor, 2, 4, 3>(
        new PoseReprojectionCostFunctor(point2D, point3D, camera_params, sqrt_information));
  }

  template <typename T>
  bool operator()(const T* const rotation_coeffs, const T* const translation, T* residuals) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(rotation_coeffs);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(translation);
    const Eigen::Matrix<T, 3, 1> point_in_cam = rotation * point3D_.cast<T>() + t;
    std::array<T, CameraModel::kNumParams> params;
    for (size_t i = 0; i < CameraModel::kNumParams; ++i) {
      params[i] = T(camera_params_[i]);
    }
    T projected[2];
    CameraModel::ImgFromCam(params.data(), point_in_cam[0], point_in_cam[1], point_in_cam[2],
                            &projected[0], &projected[1]);
    const T error_x = projected[0] - T(point2D_.x());
    const T error_y = projected[1] - T(point2D_.y());
    residuals[0] = T(sqrt_information_(0, 0)) * error_x + T(sqrt_information_(0, 1)) * error_y;
    residuals[1] = T(sqrt_information_(1, 0)) * error_x + T(sqrt_information_(1, 1)) * error_y;
    return true;
  }

 private:
  const Eigen::Vector2d point2D_;
  const Eigen::Vector3d point3D_;
  const Eigen::Matrix2d sqrt_information_;
  std::array<double, CameraModel::kNumParams> camera_params_;
};

ceres::LossFunction* CreateLossFunction(const AbsolutePoseRefinementOptions& options) {
  using Type = AbsolutePoseRefinementOptions::LossFunctionType;
  switch (options.loss_function_type) {
    case Type::kTrivial: return nullptr;
    case Type::kHuber: return new ceres::HuberLoss(options.loss_function_scale);
    case Type::kCauchy: return new ceres::CauchyLoss(options.loss_function_scale);
  }
  return nullptr;
}

}  // namespace

bool AbsolutePoseRefinementOptions::Check() const {
  using Type = LossFunctionType;
  const bool known_loss = loss_function_type == Type::kTrivial ||
                          loss_function_type == Type::kHuber || loss_function_type == Type::kCauchy;
  CHECK_OPTION(known_loss, loss_function_type, "be kTrivial, kHuber or kCauchy");
  CHECK_OPTION_GT(loss_function_scale, 0.0);
  CHECK_OPTION_FINITE(loss_function_scale);
  CHECK_OPTION_GE(max_num_iterations, 1);
  CHECK_OPTION_GE(function_tolerance, 0.0);
  return true;
}

bool RefineAbsolutePose(const AbsolutePoseRefinementOptions& options,
                        const std::vector<char>& inlier_mask,
                        const std::vector<Eigen::Vector2d>& points2D,
                        const std::vector<Eigen::Vector3d>& points3D, const Camera& camera,
                        Rigid3d* cam_from_world,
                        const std::vector<Eigen::Matrix2d>* sqrt_information) {
  if (points2D.size() != points3D.size() || inlier_mask.size() != points2D.size() ||
      (sqrt_information != nullptr && sqrt_information->size() != points2D.size())) {
    ThrowError("RefineAbsolutePose: ", points2D.size(), " points2D, ", points3D.size(),
               " points3D, ", inlier_mask.size(), " inlier mask entries and ",
               sqrt_information == nullptr ? points2D.size() : sqrt_information->size(),
               " information matrices differ");
  }
  ThrowIfInvalid(options, "AbsolutePoseRefinementOptions (RefineAbsolutePose)");
  if (!camera.HasValidParams()) {
    ThrowError("RefineAbsolutePose: camera ", camera.camera_id, " has model ",
               static_cast<int>(camera.model_id), " with ", camera.params.size(),
               " parameters, which cannot project");
  }

  Eigen::Quaterniond rotation = cam_from_world->rotation.normalized();
  Eigen::Vector3d translation = cam_from_world->translation;

  size_t num_inliers = 0;
  for (const char is_inlier : inlier_mask) num_inliers += is_inlier != 0;
  if (num_inliers < 3) return false;

  ceres::Problem problem;
  // One loss function shared by all residual blocks; the problem owns it.
  ceres::LossFunction* loss_function = CreateLossFunction(options);
  VisitCameraModel(camera.model_id, [&](auto model) {
    using CameraModel = decltype(model);
    for (size_t i = 0; i < points2D.size(); ++i) {
      if (!inlier_mask[i]) continue;
      const Eigen::Matrix2d weight =
          sqrt_information == nullptr ? Eigen::Matrix2d::Identity() : (*sqrt_information)[i];
      problem.AddResidualBlock(PoseReprojectionCostFunctor<CameraModel>::Create(
                                   points2D[i], points3D[i], camera.params, weight),
                               loss_function, rotation.coeffs().data(), translation.data());
    }
  });
  problem.SetManifold(rotation.coeffs().data(), new ceres::EigenQuaternionManifold);

  ceres::Solver::Options solver_options = SmallProblemSolverOptions(options.max_num_iterations);
  solver_options.function_tolerance = options.function_tolerance;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (options.print_summary) LOG(INFO) << summary.BriefReport();
  if (!summary.IsSolutionUsable() || !rotation.coeffs().allFinite() || !translation.allFinite()) {
    return false;
  }
  cam_from_world->rotation = rotation.normalized();
  cam_from_world->translation = translation;
  return true;
}

}  // namespace anchorloc
