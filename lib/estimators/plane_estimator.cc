#include "estimators/plane_estimator.h"

#include <Eigen/Eigenvalues>

#include "util/option_check.h"

namespace anchorloc {

std::optional<Plane> FitPlane(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 3) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& point : points) mean += point;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& point : points) {
    scatter += (point - mean) * (point - mean).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  if (solver.info() != Eigen::Success) return std::nullopt;
  // Eigenvalues ascending: a line has two that vanish next to the largest.
  const Eigen::Vector3d spread = solver.eigenvalues();
  if (!(spread(1) > 1e-12 * spread(2))) return std::nullopt;
  Plane plane;
  plane.normal = solver.eigenvectors().col(0).normalized();
  plane.offset = plane.normal.dot(mean);
  return plane;
}

void PlaneEstimator::Estimate(const std::vector<X_t>& points, const std::vector<Y_t>& /*unused*/,
                              std::vector<M_t>* models) {
  models->clear();
  if (std::optional<Plane> plane = FitPlane(points)) models->push_back(*plane);
}

void PlaneEstimator::Residuals(const std::vector<X_t>& points, const std::vector<Y_t>& /*unused*/,
                               const M_t& plane, std::vector<double>* residuals) {
  residuals->resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const double distance = plane.SignedDistance(points[i]);
    (*residuals)[i] = distance * distance;
  }
}

std::optional<RobustPlane> EstimatePlaneRobust(const std::vector<Eigen::Vector3d>& points,
                                               const RANSACOptions& options) {
  ThrowIfInvalid(options, "RANSACOptions (EstimatePlaneRobust)");
  LORANSAC<PlaneEstimator, PlaneEstimator> ransac(options);
  auto report = ransac.Estimate(points, points);
  if (!report.success) return std::nullopt;
  RobustPlane result;
  result.plane = report.model;
  result.inlier_mask = std::move(report.inlier_mask);
  result.num_inliers = report.support.num_inliers;
  return result;
}

}  // namespace anchorloc
