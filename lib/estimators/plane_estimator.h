// Planes through 3D points: the total-least-squares plane (the point cloud's
// direction of least variance, Pearson 1901) plain and inside LO-RANSAC.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "estimators/ransac.h"

namespace anchorloc {

// The plane n . x = d with |n| = 1.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  double SignedDistance(const Eigen::Vector3d& point) const { return normal.dot(point) - offset; }
};

// The plane minimising the sum of squared point distances; nullopt for fewer
// than 3 points or points (nearly) on one line.
std::optional<Plane> FitPlane(const std::vector<Eigen::Vector3d>& points);

// RANSAC estimator (concept in estimators/ransac.h) on points alone (X and Y
// are the same points): FitPlane on 3 or more; residual = squared distance.
// Non-minimal too, so it is also its own local estimator.
struct PlaneEstimator {
  static const int kMinNumSamples = 3;
  using X_t = Eigen::Vector3d;
  using Y_t = Eigen::Vector3d;
  using M_t = Plane;
  static void Estimate(const std::vector<X_t>& points, const std::vector<Y_t>& unused,
                       std::vector<M_t>* models);
  static void Residuals(const std::vector<X_t>& points, const std::vector<Y_t>& unused,
                        const M_t& plane, std::vector<double>* residuals);
};

// A plane fitted by LO-RANSAC, refined on its inliers.
struct RobustPlane {
  Plane plane;
  std::vector<char> inlier_mask;  // != 0 for points within max_error
  size_t num_inliers = 0;
};

// LO-RANSAC with PlaneEstimator (options.max_error: a distance); nullopt if
// no plane has 3 inliers. Throws anchorloc::Error if the options are invalid.
std::optional<RobustPlane> EstimatePlaneRobust(const std::vector<Eigen::Vector3d>& points,
                                               const RANSACOptions& options);

}  // namespace anchorloc
