// Final non-linear refinement of an absolute pose with Ceres: robustified
// pixel reprojection error through the camera's own (distorting) model, as in
// COLMAP's RefineAbsolutePose (src/estimators/pose.h).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "scene/camera.h"

namespace anchorloc {

struct AbsolutePoseRefinementOptions {
  enum class LossFunctionType { kTrivial, kHuber, kCauchy };

  // Robust loss on the squared pixel residual norm; kCauchy as COLMAP.
  LossFunctionType loss_function_type = LossFunctionType::kCauchy;

  // Scale of the robust loss in pixels (> 0): residuals well below it count
  // quadratically, those far above it are down-weighted.
  double loss_function_scale = 1.0;

  // Ceres limits: iterations (>= 1) and the relative cost change (>= 0)
  // below which the solver stops.
  int max_num_iterations = 100;
  double function_tolerance = 1e-10;

  // Log Ceres' brief report at INFO level.
  bool print_summary = false;

  bool Check() const;
};

// Refines *cam_from_world to minimise the robust sum of pixel reprojection
// errors of the pairs with inlier_mask[i] != 0; camera intrinsics and 3D
// points stay fixed. The rotation lives on the unit-quaternion manifold
// (Eigen's x, y, z, w storage). Throws anchorloc::Error if the sizes differ,
// the options are invalid or the camera model is unsupported.
// With `sqrt_information` (one 2x2 matrix a pair, or null), pair i's residual
// is sqrt_information[i] times its pixel error before the loss: the
// Mahalanobis form of a weighted least-squares pose (Hartley & Zisserman,
// "Multiple View Geometry", 2nd ed., Sec. 4.2.5 and A6.4); the identity gives
// the unweighted refinement.
// @return false (leaving *cam_from_world unchanged) for fewer than 3 inliers
//         or if Ceres reports no usable solution.
bool RefineAbsolutePose(const AbsolutePoseRefinementOptions& options,
                        const std::vector<char>& inlier_mask,
                        const std::vector<Eigen::Vector2d>& points2D,
                        const std::vector<Eigen::Vector3d>& points3D, const Camera& camera,
                        Rigid3d* cam_from_world,
                        const std::vector<Eigen::Matrix2d>* sqrt_information = nullptr);

}  // namespace anchorloc
