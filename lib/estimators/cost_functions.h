// Ceres reprojection-error cost functions, templated over the camera model
// (scene/camera_models_impl.h concept), with analytic Jacobians for the pose
// and the point. The camera model's own derivatives come from forward-mode
// automatic differentiation of its projection alone: 3 or kNumParams partials
// instead of the 13 to 22 of the whole observation, whose evaluation led the
// profile of a real sequence's registration.
//
// Pose parameterization: cam_from_world rotation as an Eigen::Quaterniond's
// coeffs() block, stored (x, y, z, w), so a variable rotation block needs
// ceres::EigenQuaternionManifold (ceres::QuaternionManifold expects w first);
// translation as 3 doubles. Residuals are in pixels: projected minus observed.
// Bundle adjustment: Triggs et al., "Bundle Adjustment - A Modern Synthesis",
// Vision Algorithms 1999; COLMAP 3.8 src/base/cost_functions.h.
#pragma once

#include <array>

#include <ceres/cost_function.h>
#include <ceres/jet.h>
#include <ceres/sized_cost_function.h>
#include <ceres/solver.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/epipolar.h"
#include "geometry/rigid3.h"
#include "scene/camera_models_impl.h"

namespace anchorloc {

// Ceres options for a small dense problem (one pose, one transform): dense QR
// on one thread, silent, at most max_num_iterations.
inline ceres::Solver::Options SmallProblemSolverOptions(int max_num_iterations) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_num_iterations;
  options.minimizer_progress_to_stdout = false;
  options.logging_type = ceres::SILENT;
  options.num_threads = 1;
  return options;
}

using RowMajorMatrix23d = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;
using RowMajorMatrix34d = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;

// Eigen's product of the quaternion with coeffs (x, y, z, w) and `point`,
// which assumes a unit quaternion: p + 2w (v x p) + 2 v x (v x p) with v =
// (x, y, z). Also its Jacobians, of that expression as written (not of the
// normalized rotation), with respect to the 4 coefficients and the point.
inline Eigen::Vector3d RotateAndDifferentiate(const double* quaternion_coeffs,
                                              const Eigen::Vector3d& point,
                                              RowMajorMatrix34d* d_coeffs,
                                              Eigen::Matrix3d* d_point) {
  const Eigen::Map<const Eigen::Quaterniond> rotation(quaternion_coeffs);
  const Eigen::Vector3d v = rotation.vec();
  const double w = rotation.w();
  if (d_coeffs != nullptr) {
    // d/dv [2w (v x p)] = -2w [p]x; d/dv [2 v x (v x p)] = 2 (v p^T + (v.p) I - 2 p v^T).
    d_coeffs->leftCols<3>() =
        -2.0 * w * CrossProductMatrix(point) +
        2.0 * (v * point.transpose() + v.dot(point) * Eigen::Matrix3d::Identity() -
               2.0 * point * v.transpose());
    d_coeffs->col(3) = 2.0 * v.cross(point);
  }
  if (d_point != nullptr) {
    *d_point = Eigen::Matrix3d::Identity() + 2.0 * w * CrossProductMatrix(v) +
               2.0 * (v * v.transpose() - v.squaredNorm() * Eigen::Matrix3d::Identity());
  }
  return rotation * point;
}

// The pixel of `point_in_cam` under the model, and, if d_point is given, its
// 2x3 Jacobian with respect to the point.
template <typename CameraModel>
Eigen::Vector2d ProjectAndDifferentiate(const double* camera_params,
                                        const Eigen::Vector3d& point_in_cam,
                                        RowMajorMatrix23d* d_point) {
  Eigen::Vector2d pixel;
  if (d_point == nullptr) {
    CameraModel::ImgFromCam(camera_params, point_in_cam[0], point_in_cam[1], point_in_cam[2],
                            &pixel[0], &pixel[1]);
    return pixel;
  }
  using Jet = ceres::Jet<double, 3>;
  std::array<Jet, CameraModel::kNumParams> params;
  for (size_t i = 0; i < CameraModel::kNumParams; ++i) params[i] = Jet(camera_params[i]);
  Jet x, y;
  CameraModel::ImgFromCam(params.data(), Jet(point_in_cam[0], 0), Jet(point_in_cam[1], 1),
                          Jet(point_in_cam[2], 2), &x, &y);
  pixel << x.a, y.a;
  d_point->row(0) = x.v.transpose();
  d_point->row(1) = y.v.transpose();
  return pixel;
}

// The 2 x kNumParams Jacobian (row-major) of the pixel of `point_in_cam` with
// respect to the camera parameters.
template <typename CameraModel>
void DifferentiateIntrinsics(const double* camera_params, const Eigen::Vector3d& point_in_cam,
                             double* jacobian) {
  constexpr int kNumParams = static_cast<int>(CameraModel::kNumParams);
  using Jet = ceres::Jet<double, kNumParams>;
  std::array<Jet, kNumParams> params;
  for (int i = 0; i < kNumParams; ++i) params[i] = Jet(camera_params[i], i);
  Jet x, y;
  CameraModel::ImgFromCam(params.data(), Jet(point_in_cam[0]), Jet(point_in_cam[1]),
                          Jet(point_in_cam[2]), &x, &y);
  Eigen::Map<Eigen::Matrix<double, 2, kNumParams, Eigen::RowMajor>> map(jacobian);
  map.row(0) = x.v.transpose();
  map.row(1) = y.v.transpose();
}

// Residual of one observation with a variable pose, point and intrinsics.
// Parameter blocks: rotation (4, Eigen x,y,z,w), translation (3), point3D
// (3), camera params (CameraModel::kNumParams). Jacobians of constant blocks
// are not computed (Ceres asks for none).
template <typename CameraModel>
class ReprojectionErrorCostFunction
    : public ceres::SizedCostFunction<2, 4, 3, 3, CameraModel::kNumParams> {
 public:
  // inverse_sigma: the residual's factor, 1 over the keypoint's position
  // noise in units of the loss's pixels.
  explicit ReprojectionErrorCostFunction(const Eigen::Vector2d& point2D, double inverse_sigma = 1.0)
      : observed_(point2D), inverse_sigma_(inverse_sigma) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const bool want_pose =
        jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
    const bool want_point = jacobians != nullptr && jacobians[2] != nullptr;
    RowMajorMatrix34d d_coeffs;
    Eigen::Matrix3d d_point;
    const Eigen::Vector3d point_in_cam =
        RotateAndDifferentiate(parameters[0], Eigen::Map<const Eigen::Vector3d>(parameters[2]),
                               want_pose && jacobians[0] != nullptr ? &d_coeffs : nullptr,
                               want_point ? &d_point : nullptr) +
        Eigen::Map<const Eigen::Vector3d>(parameters[1]);
    RowMajorMatrix23d d_pixel;
    const Eigen::Vector2d pixel = ProjectAndDifferentiate<CameraModel>(
        parameters[3], point_in_cam, want_pose || want_point ? &d_pixel : nullptr);
    Eigen::Map<Eigen::Vector2d>{residuals} = inverse_sigma_ * (pixel - observed_);
    if (jacobians == nullptr) return true;
    d_pixel *= inverse_sigma_;
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>>{jacobians[0]} = d_pixel * d_coeffs;
    }
    if (jacobians[1] != nullptr) Eigen::Map<RowMajorMatrix23d>{jacobians[1]} = d_pixel;
    if (jacobians[2] != nullptr) Eigen::Map<RowMajorMatrix23d>{jacobians[2]} = d_pixel * d_point;
    if (jacobians[3] != nullptr) {
      DifferentiateIntrinsics<CameraModel>(parameters[3], point_in_cam, jacobians[3]);
      Eigen::Map<Eigen::VectorXd>(jacobians[3], 2 * CameraModel::kNumParams) *= inverse_sigma_;
    }
    return true;
  }

 private:
  const Eigen::Vector2d observed_;
  const double inverse_sigma_;
};

// Residual of one observation whose pose is fixed: the pose is copied into
// the cost function, so it never becomes a parameter block and cannot
// change. Parameter blocks: point3D (3), camera params
// (CameraModel::kNumParams).
template <typename CameraModel>
class ReprojectionErrorConstantPoseCostFunction
    : public ceres::SizedCostFunction<2, 3, CameraModel::kNumParams> {
 public:
  ReprojectionErrorConstantPoseCostFunction(const Rigid3d& cam_from_world,
                                            const Eigen::Vector2d& point2D,
                                            double inverse_sigma = 1.0)
      : rotation_(cam_from_world.rotation.toRotationMatrix()),
        translation_(cam_from_world.translation),
        observed_(point2D),
        inverse_sigma_(inverse_sigma) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Vector3d point_in_cam =
        rotation_ * Eigen::Map<const Eigen::Vector3d>(parameters[0]) + translation_;
    const bool want_point = jacobians != nullptr && jacobians[0] != nullptr;
    RowMajorMatrix23d d_pixel;
    const Eigen::Vector2d pixel = ProjectAndDifferentiate<CameraModel>(
        parameters[1], point_in_cam, want_point ? &d_pixel : nullptr);
    Eigen::Map<Eigen::Vector2d>{residuals} = inverse_sigma_ * (pixel - observed_);
    if (want_point) {
      Eigen::Map<RowMajorMatrix23d>{jacobians[0]} = inverse_sigma_ * d_pixel * rotation_;
    }
    if (jacobians != nullptr && jacobians[1] != nullptr) {
      DifferentiateIntrinsics<CameraModel>(parameters[1], point_in_cam, jacobians[1]);
      Eigen::Map<Eigen::VectorXd>(jacobians[1], 2 * CameraModel::kNumParams) *= inverse_sigma_;
    }
    return true;
  }

 private:
  const Eigen::Matrix3d rotation_;
  const Eigen::Vector3d translation_;
  const Eigen::Vector2d observed_;
  const double inverse_sigma_;
};

// ReprojectionErrorCostFunction for a runtime model id (the caller, usually
// a ceres::Problem, owns it); throws anchorloc::Error for unsupported models.
inline ceres::CostFunction* CreateReprojectionErrorCostFunction(CameraModelId model_id,
                                                                const Eigen::Vector2d& point2D,
                                                                double inverse_sigma = 1.0) {
  return VisitCameraModel(model_id, [&](auto model) -> ceres::CostFunction* {
    return new ReprojectionErrorCostFunction<decltype(model)>(point2D, inverse_sigma);
  });
}

// ReprojectionErrorConstantPoseCostFunction for a runtime model id (the
// caller owns it); throws anchorloc::Error for unsupported models.
inline ceres::CostFunction* CreateReprojectionErrorConstantPoseCostFunction(
    CameraModelId model_id, const Rigid3d& cam_from_world, const Eigen::Vector2d& point2D,
    double inverse_sigma = 1.0) {
  return VisitCameraModel(model_id, [&](auto model) -> ceres::CostFunction* {
    return new ReprojectionErrorConstantPoseCostFunction<decltype(model)>(cam_from_world, point2D,
                                                                          inverse_sigma);
  });
}

}  // namespace anchorloc
