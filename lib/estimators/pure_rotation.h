// The rotation between two views of a camera that turned without moving (a
// look round on the spot): unit bearings b2 = R b1, R from two or more pairs
// in closed form (the orthogonal Procrustes problem: Kabsch, Acta Cryst. A32,
// 1976; Horn, JOSA A 4(4), 1987, without scale or translation), in
// LO-RANSAC. Where the camera also moved, points at different depths shift
// against each other (parallax) and the model fails: that failure is what
// tells a turn from a move. An essential matrix cannot tell it: without a
// baseline its translation is undetermined.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "scene/camera.h"

namespace anchorloc {

// RANSAC estimator (concept in estimators/ransac.h) of R with y = R x for
// unit bearings: Kabsch on 2 or more pairs (least squares beyond 2, so it is
// its own local estimator); residual = squared chord |y - R x|^2 (about the
// squared angle in radians).
struct RotationKabschEstimator {
  static const int kMinNumSamples = 2;
  using X_t = Eigen::Vector3d;  // unit bearing in view 1
  using Y_t = Eigen::Vector3d;  // unit bearing in view 2
  using M_t = Eigen::Matrix3d;  // cam2_from_cam1 rotation
  static void Estimate(const std::vector<X_t>& bearings1, const std::vector<Y_t>& bearings2,
                       std::vector<M_t>* models);
  static void Residuals(const std::vector<X_t>& bearings1, const std::vector<Y_t>& bearings2,
                        const M_t& rotation, std::vector<double>* residuals);
};

struct PureRotationOptions {
  // Inlier threshold on the angle between a bearing and its rotated match,
  // as pixels at the mean focal length (> 0): parallax beyond it is a move.
  double max_error_px = 3.0;
  // Fewest inliers for a rotation (>= 2), and the share of all pairs they
  // must make up: parallax splits a moving camera's pairs into a minority
  // that one rotation fits.
  size_t min_num_inliers = 12;
  double min_inlier_share = 0.7;
  // RANSAC: the worst inlier ratio planned for, trial bound and seed.
  double min_inlier_ratio = 0.25;
  size_t max_num_trials = 2000;
  int64_t random_seed = 0;

  bool Check() const;
};

struct PureRotationResult {
  Eigen::Matrix3d cam2_from_cam1 = Eigen::Matrix3d::Identity();
  std::vector<char> inlier_mask;  // per pair
  size_t num_inliers = 0;
};

// The rotation of camera2 against camera1 from pixels points1[i] <->
// points2[i] (each camera's model undistorts them); nullopt if RANSAC fails,
// or the inliers fall below min_num_inliers or min_inlier_share of the
// pairs. Throws anchorloc::Error on differing sizes or invalid options.
std::optional<PureRotationResult> EstimatePureRotation(const PureRotationOptions& options,
                                                       const Camera& camera1, const Camera& camera2,
                                                       const std::vector<Eigen::Vector2d>& points1,
                                                       const std::vector<Eigen::Vector2d>& points2);

}  // namespace anchorloc
