#include "estimators/pose_refinement.h"

#include <array>
#include <cmath>
#include <memory>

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
// square-root information matrix, with analytic Jacobians. Parameter blocks:
// rotation (4, Eigen x, y, z, w) and translation (3). Intrinsics are copied
// into the cost function, so they cannot change.
template <typename CameraModel>
class PoseReprojectionCostFunction : public ceres::SizedCostFunction<2, 4, 3> {
 public:
  PoseReprojectionCostFunction(const Eigen::Vector2d& point2D, const Eigen::Vector3d& point3D,
                               const std::vector<double>& camera_params,
                               const Eigen::Matrix2d& sqrt_information)
      : point2D_(point2D), point3D_(point3D), sqrt_information_(sqrt_information) {
    CHECK_EQ(camera_params.size(), CameraModel::kNumParams);
    std::copy(camera_params.begin(), camera_params.end(), camera_params_.begin());
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const bool want_jacobians =
        jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
    RowMajorMatrix34d d_coeffs;
    const Eigen::Vector3d point_in_cam =
        RotateAndDifferentiate(parameters[0], point3D_,
                               want_jacobians && jacobians[0] != nullptr ? &d_coeffs : nullptr,
                               nullptr) +
        Eigen::Map<const Eigen::Vector3d>(parameters[1]);
    RowMajorMatrix23d d_pixel;
    const Eigen::Vector2d pixel = ProjectAndDifferentiate<CameraModel>(
        camera_params_.data(), point_in_cam, want_jacobians ? &d_pixel : nullptr);
    Eigen::Map<Eigen::Vector2d>{residuals} = sqrt_information_ * (pixel - point2D_);
    if (!want_jacobians) return true;
    const RowMajorMatrix23d weighted = sqrt_information_ * d_pixel;
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>>{jacobians[0]} = weighted * d_coeffs;
    }
    if (jacobians[1] != nullptr) Eigen::Map<RowMajorMatrix23d>{jacobians[1]} = weighted;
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
      problem.AddResidualBlock(new PoseReprojectionCostFunction<CameraModel>(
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
