// Ceres reprojection-error cost functions, templated over the camera model
// (scene/camera_models_impl.h concept) and differentiated automatically.
//
// Pose parameterization: cam_from_world rotation as an Eigen::Quaterniond's
// coeffs() block, stored (x, y, z, w), so a variable rotation block needs
// ceres::EigenQuaternionManifold (ceres::QuaternionManifold expects w first);
// translation as 3 doubles. Residuals are in pixels: projected minus observed.
// Bundle adjustment: Triggs et al., "Bundle Adjustment - A Modern Synthesis",
// Vision Algorithms 1999; COLMAP 3.8 src/base/cost_functions.h.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/solver.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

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

// Pixel projection of a point in camera coordinates with a templated model.
template <typename CameraModel, typename T>
void ProjectWithModel(const T* camera_params, const Eigen::Matrix<T, 3, 1>& point_in_cam,
                      T* residuals) {
  CameraModel::ImgFromCam(camera_params, point_in_cam[0], point_in_cam[1], point_in_cam[2],
                          &residuals[0], &residuals[1]);
}

// Residual of one observation with a variable pose, point and intrinsics.
// Parameter blocks: rotation (4, Eigen x,y,z,w), translation (3), point3D
// (3), camera params (CameraModel::kNumParams).
template <typename CameraModel>
class ReprojectionErrorCostFunctor {
 public:
  explicit ReprojectionErrorCostFunctor(const Eigen::Vector2d& point2D)
      : observed_x_(point2D.x()), observed_y_(point2D.y()) {}

  // A new cost function; the caller (usually a ceres::Problem) owns it.
  static ceres::CostFunction* Create(const Eigen::Vector2d& point2D) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorCostFunctor, 2, 4, 3, 3,
                                           CameraModel::kNumParams>(
        new ReprojectionErrorCostFunctor(point2D));
  }

  template <typename T>
  bool operator()(const T* const cam_from_world_rotation, const T* const cam_from_world_translation,
                  const T* const point3D, const T* const camera_params, T* residuals) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(cam_from_world_rotation);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> translation(cam_from_world_translation);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> point(point3D);
    // Eigen's quaternion-vector product assumes a unit quaternion, which the
    // manifold maintains.
    const Eigen::Matrix<T, 3, 1> point_in_cam = rotation * point + translation;
    ProjectWithModel<CameraModel>(camera_params, point_in_cam, residuals);
    residuals[0] -= T(observed_x_);
    residuals[1] -= T(observed_y_);
    return true;
  }

 private:
  const double observed_x_;
  const double observed_y_;
};

// Residual of one observation whose pose is fixed: the pose is copied into
// the functor, so it never becomes a parameter block and cannot change.
// Parameter blocks: point3D (3), camera params (CameraModel::kNumParams).
template <typename CameraModel>
class ReprojectionErrorConstantPoseCostFunctor {
 public:
  ReprojectionErrorConstantPoseCostFunctor(const Rigid3d& cam_from_world,
                                           const Eigen::Vector2d& point2D)
      : rotation_(cam_from_world.rotation.toRotationMatrix()),
        translation_(cam_from_world.translation),
        observed_x_(point2D.x()),
        observed_y_(point2D.y()) {}

  // A new cost function; the caller (usually a ceres::Problem) owns it.
  static ceres::CostFunction* Create(const Rigid3d& cam_from_world,
                                     const Eigen::Vector2d& point2D) {
    return new ceres::AutoDiffCostFunction<ReprojectionErrorConstantPoseCostFunctor, 2, 3,
                                           CameraModel::kNumParams>(
        new ReprojectionErrorConstantPoseCostFunctor(cam_from_world, point2D));
  }

  template <typename T>
  bool operator()(const T* const point3D, const T* const camera_params, T* residuals) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> point(point3D);
    const Eigen::Matrix<T, 3, 1> point_in_cam =
        rotation_.cast<T>() * point + translation_.cast<T>();
    ProjectWithModel<CameraModel>(camera_params, point_in_cam, residuals);
    residuals[0] -= T(observed_x_);
    residuals[1] -= T(observed_y_);
    return true;
  }

 private:
  const Eigen::Matrix3d rotation_;
  const Eigen::Vector3d translation_;
  const double observed_x_;
  const double observed_y_;
};

// ReprojectionErrorCostFunctor for a runtime model id; throws
// anchorloc::Error for unsupported models.
inline ceres::CostFunction* CreateReprojectionErrorCostFunction(CameraModelId model_id,
                                                                const Eigen::Vector2d& point2D) {
  return VisitCameraModel(model_id, [&](auto model) -> ceres::CostFunction* {
    using CameraModel = decltype(model);
    return ReprojectionErrorCostFunctor<CameraModel>::Create(point2D);
  });
}

// ReprojectionErrorConstantPoseCostFunctor for a runtime model id; throws
// anchorloc::Error for unsupported models.
inline ceres::CostFunction* CreateReprojectionErrorConstantPoseCostFunction(
    CameraModelId model_id, const Rigid3d& cam_from_world, const Eigen::Vector2d& point2D) {
  return VisitCameraModel(model_id, [&](auto model) -> ceres::CostFunction* {
    using CameraModel = decltype(model);
    return ReprojectionErrorConstantPoseCostFunctor<CameraModel>::Create(cam_from_world, point2D);
  });
}

}  // namespace anchorloc
