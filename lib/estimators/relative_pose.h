// Relative pose of two calibrated views from point matches: the essential
// matrix by the normalized eight-point algorithm (Longuet-Higgins, Nature
// 1981; Hartley, "In Defense of the Eight-Point Algorithm", IEEE TPAMI 19(6),
// 1997), projected onto the essential matrices, in LO-RANSAC on the Sampson
// error; the pose is the one of its four decompositions that puts the most
// inliers in front of both cameras (Hartley & Zisserman, "Multiple View
// Geometry", 2nd ed., Sec. 9.6.2). The translation has unit length: two views
// alone do not fix the scale.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "estimators/ransac.h"
#include "geometry/rigid3.h"
#include "scene/camera.h"

namespace anchorloc {

// RANSAC estimator (concept in estimators/ransac.h) of E with x2^T E x1 = 0
// for normalized image points (x/z, y/z): the eight-point algorithm on 8 or
// more pairs (least squares beyond 8, so it is its own local estimator);
// residual = squared Sampson error in normalized units.
struct EssentialMatrixEightPointEstimator {
  static const int kMinNumSamples = 8;
  using X_t = Eigen::Vector2d;  // normalized point in view 1
  using Y_t = Eigen::Vector2d;  // normalized point in view 2
  using M_t = Eigen::Matrix3d;  // E, view 1 -> view 2
  static void Estimate(const std::vector<X_t>& points1, const std::vector<Y_t>& points2,
                       std::vector<M_t>* models);
  static void Residuals(const std::vector<X_t>& points1, const std::vector<Y_t>& points2,
                        const M_t& essential, std::vector<double>* residuals);
};

// The two rotations and the unit translation of E = [t]_x R: the poses
// (R1, t), (R1, -t), (R2, t), (R2, -t) (H&Z Result 9.19).
void DecomposeEssentialMatrix(const Eigen::Matrix3d& essential, Eigen::Matrix3d* rotation1,
                              Eigen::Matrix3d* rotation2, Eigen::Vector3d* translation);

// Of E's four poses, cam2_from_cam1 with the most pairs (those with mask[i]
// set) triangulated in front of both cameras; *num_in_front (if not null)
// their number. nullopt if none has any.
std::optional<Rigid3d> PoseFromEssentialMatrix(const Eigen::Matrix3d& essential,
                                               const std::vector<Eigen::Vector2d>& points1,
                                               const std::vector<Eigen::Vector2d>& points2,
                                               const std::vector<char>& mask,
                                               size_t* num_in_front = nullptr);

struct RelativePoseOptions {
  // Inlier threshold on the Sampson error, pixels (> 0).
  double max_error_px = 4.0;
  // Fewest inliers in front of both cameras for a pose (>= 8).
  size_t min_num_inliers = 15;
  // RANSAC: the worst inlier ratio planned for, trial bounds and seed.
  double min_inlier_ratio = 0.25;
  size_t min_num_trials = 100;
  size_t max_num_trials = 10000;
  int64_t random_seed = 0;

  bool Check() const;
};

struct RelativePoseResult {
  Rigid3d cam2_from_cam1;  // |translation| = 1
  Eigen::Matrix3d essential = Eigen::Matrix3d::Zero();
  // Per pair: a RANSAC inlier in front of both cameras.
  std::vector<char> inlier_mask;
  size_t num_inliers = 0;
};

// The relative pose of camera2 to camera1 from pixels points1[i] <-> points2[i]
// (each camera's own model undistorts them); nullopt if RANSAC fails or fewer
// than min_num_inliers inliers lie in front of both cameras. Throws
// anchorloc::Error on differing sizes or invalid options.
std::optional<RelativePoseResult> EstimateRelativePose(const RelativePoseOptions& options,
                                                       const Camera& camera1, const Camera& camera2,
                                                       const std::vector<Eigen::Vector2d>& points1,
                                                       const std::vector<Eigen::Vector2d>& points2);

}  // namespace anchorloc
