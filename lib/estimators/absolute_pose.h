// Absolute camera pose from 2D-3D correspondences: P3P inside LO-RANSAC with a
// non-minimal Levenberg-Marquardt refinement, as in COLMAP's
// EstimateAbsolutePose (src/estimators/pose.h).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "estimators/ransac.h"
#include "geometry/rigid3.h"
#include "scene/camera.h"

namespace anchorloc {

// Squared reprojection error on the normalized image plane (z = 1) of each
// world point under cam_from_world; max double for points with depth <= 0.
void ComputeSquaredNormalizedReprojectionErrors(
    const std::vector<Eigen::Vector2d>& points2D_normalized,
    const std::vector<Eigen::Vector3d>& points3D, const Rigid3d& cam_from_world,
    std::vector<double>* squared_errors);

// Minimal estimator (RANSAC concept in estimators/ransac.h): Lambda Twist P3P
// (Persson & Nordberg, ECCV 2018) on normalized image points, up to 4 models.
struct AbsolutePoseEstimator {
  static const int kMinNumSamples = 3;
  using X_t = Eigen::Vector2d;  // Normalized image point (x/z, y/z).
  using Y_t = Eigen::Vector3d;  // World point.
  using M_t = Rigid3d;          // cam_from_world.

  static void Estimate(const std::vector<X_t>& points2D, const std::vector<Y_t>& points3D,
                       std::vector<M_t>* cam_from_world);

  // Squared normalized-plane reprojection errors.
  static void Residuals(const std::vector<X_t>& points2D, const std::vector<Y_t>& points3D,
                        const M_t& cam_from_world, std::vector<double>* residuals) {
    ComputeSquaredNormalizedReprojectionErrors(points2D, points3D, cam_from_world, residuals);
  }
};

// Non-minimal estimator for LO-RANSAC. Estimate: normalized DLT
// (Hartley & Zisserman, "Multiple View Geometry", 2nd ed., Sec. 7.1) followed
// by Refine. Refine: Levenberg-Marquardt on the normalized-plane
// reprojection error (least squares over the given pairs) from *model.
struct AbsolutePoseRefinementEstimator {
  static const int kMinNumSamples = 6;
  using X_t = Eigen::Vector2d;
  using Y_t = Eigen::Vector3d;
  using M_t = Rigid3d;

  static void Estimate(const std::vector<X_t>& points2D, const std::vector<Y_t>& points3D,
                       std::vector<M_t>* cam_from_world);

  // Returns false (leaving *cam_from_world) for fewer than 3 pairs or a
  // degenerate system; otherwise true with a pose no worse than the input.
  static bool Refine(const std::vector<X_t>& points2D, const std::vector<Y_t>& points3D,
                     M_t* cam_from_world);

  static void Residuals(const std::vector<X_t>& points2D, const std::vector<Y_t>& points3D,
                        const M_t& cam_from_world, std::vector<double>* residuals) {
    ComputeSquaredNormalizedReprojectionErrors(points2D, points3D, cam_from_world, residuals);
  }
};

struct AbsolutePoseEstimationOptions {
  // RANSAC settings; ransac_options.max_error is in PIXELS here and is
  // converted to normalized units by the camera's mean focal length.
  RANSACOptions ransac_options;

  // Fewest inliers for a pose to be returned (>= 3).
  size_t min_num_inliers = 15;

  // COLMAP 3.8's defaults: 12 px, high confidence and at least 100 trials so
  // that adaptive stopping does not end too early.
  AbsolutePoseEstimationOptions() {
    ransac_options.max_error = 12.0;
    ransac_options.min_num_trials = 100;
    ransac_options.max_num_trials = 10000;
    ransac_options.confidence = 0.99999;
  }

  bool Check() const;
};

struct AbsolutePoseResult {
  Rigid3d cam_from_world;
  // inlier_mask[i] != 0 if pair i reprojects within the threshold.
  std::vector<char> inlier_mask;
  size_t num_inliers = 0;
  size_t num_trials = 0;  // RANSAC trials drawn.
};

// Pose of `camera` from pixel observations points2D[i] of world points
// points3D[i] (LO-RANSAC over P3P). Throws anchorloc::Error if the sizes
// differ, the options are invalid or the camera cannot unproject.
// @return The pose, or nullopt if RANSAC failed or found fewer than
//         options.min_num_inliers inliers.
std::optional<AbsolutePoseResult> EstimateAbsolutePose(
    const AbsolutePoseEstimationOptions& options, const Camera& camera,
    const std::vector<Eigen::Vector2d>& points2D, const std::vector<Eigen::Vector3d>& points3D);

}  // namespace anchorloc
