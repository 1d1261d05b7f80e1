#include "estimators/absolute_pose.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "estimators/solvers/p3p.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// Points closer to the image plane than this are "behind" the camera.
constexpr double kMinDepth = std::numeric_limits<double>::epsilon();

// Cost of a point behind the camera inside the refinement: far above any
// inlier's squared normalized error, so steps that flip points are rejected.
constexpr double kBehindCameraCost = 1.0;

// Sum of squared normalized reprojection errors, points behind the camera
// counting kBehindCameraCost.
double ReprojectionCost(const std::vector<Eigen::Vector2d>& points2D,
                        const std::vector<Eigen::Vector3d>& points3D, const Eigen::Matrix3d& R,
                        const Eigen::Vector3d& t) {
  double cost = 0.0;
  for (size_t i = 0; i < points2D.size(); ++i) {
    const Eigen::Vector3d p = R * points3D[i] + t;
    if (p.z() <= kMinDepth) {
      cost += kBehindCameraCost;
      continue;
    }
    cost += (p.hnormalized() - points2D[i]).squaredNorm();
  }
  return cost;
}

// Rotation exp([omega]_x) as a unit quaternion.
Eigen::Quaterniond QuaternionExp(const Eigen::Vector3d& omega) {
  const double angle = omega.norm();
  if (angle < 1e-12) {
    return Eigen::Quaterniond(1.0, 0.5 * omega.x(), 0.5 * omega.y(), 0.5 * omega.z()).normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega / angle));
}

}  // namespace

void ComputeSquaredNormalizedReprojectionErrors(
    const std::vector<Eigen::Vector2d>& points2D_normalized,
    const std::vector<Eigen::Vector3d>& points3D, const Rigid3d& cam_from_world,
    std::vector<double>* squared_errors) {
  const size_t num_points = points2D_normalized.size();
  squared_errors->resize(num_points);
  const Eigen::Matrix3d R = cam_from_world.rotation.toRotationMatrix();
  const Eigen::Vector3d& t = cam_from_world.translation;
  for (size_t i = 0; i < num_points; ++i) {
    const Eigen::Vector3d p = R * points3D[i] + t;
    if (p.z() <= kMinDepth) {
      (*squared_errors)[i] = std::numeric_limits<double>::max();
      continue;
    }
    const double inverse_depth = 1.0 / p.z();
    const double dx = p.x() * inverse_depth - points2D_normalized[i].x();
    const double dy = p.y() * inverse_depth - points2D_normalized[i].y();
    (*squared_errors)[i] = dx * dx + dy * dy;
  }
}

void AbsolutePoseEstimator::Estimate(const std::vector<X_t>& points2D,
                                     const std::vector<Y_t>& points3D,
                                     std::vector<M_t>* cam_from_world) {
  CHECK_EQ(points2D.size(), 3u);
  CHECK_EQ(points3D.size(), 3u);
  const std::array<Eigen::Vector3d, 3> bearings = {
      points2D[0].homogeneous(), points2D[1].homogeneous(), points2D[2].homogeneous()};
  const std::array<Eigen::Vector3d, 3> points = {points3D[0], points3D[1], points3D[2]};
  P3P(bearings, points, cam_from_world);
}

void AbsolutePoseRefinementEstimator::Estimate(const std::vector<X_t>& points2D,
                                               const std::vector<Y_t>& points3D,
                                               std::vector<M_t>* cam_from_world) {
  cam_from_world->clear();
  const size_t num_points = points2D.size();
  CHECK_EQ(num_points, points3D.size());
  if (num_points < static_cast<size_t>(kMinNumSamples)) return;

  // Hartley normalization of both point sets for a well-conditioned system.
  Eigen::Vector2d mean2D = Eigen::Vector2d::Zero();
  Eigen::Vector3d mean3D = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < num_points; ++i) {
    mean2D += points2D[i];
    mean3D += points3D[i];
  }
  mean2D /= num_points;
  mean3D /= num_points;
  double spread2D = 0.0, spread3D = 0.0;
  for (size_t i = 0; i < num_points; ++i) {
    spread2D += (points2D[i] - mean2D).norm();
    spread3D += (points3D[i] - mean3D).norm();
  }
  if (!(spread2D > 0.0 && spread3D > 0.0)) return;
  const double scale2D = std::sqrt(2.0) * num_points / spread2D;
  const double scale3D = std::sqrt(3.0) * num_points / spread3D;

  // Each pair gives two rows of A p = 0 for the 12 entries of P (row-major).
  Eigen::Matrix<double, 12, 12> AtA = Eigen::Matrix<double, 12, 12>::Zero();
  for (size_t i = 0; i < num_points; ++i) {
    const Eigen::Vector2d x = scale2D * (points2D[i] - mean2D);
    const Eigen::Vector4d X = (scale3D * (points3D[i] - mean3D)).homogeneous();
    Eigen::Matrix<double, 2, 12> rows = Eigen::Matrix<double, 2, 12>::Zero();
    rows.block<1, 4>(0, 0) = X.transpose();
    rows.block<1, 4>(0, 8) = -x.x() * X.transpose();
    rows.block<1, 4>(1, 4) = X.transpose();
    rows.block<1, 4>(1, 8) = -x.y() * X.transpose();
    AtA.noalias() += rows.transpose() * rows;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> solver(AtA);
  if (solver.info() != Eigen::Success) return;
  const Eigen::Matrix<double, 12, 1> p = solver.eigenvectors().col(0);
  Eigen::Matrix<double, 3, 4> P_normalized;
  P_normalized << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(),
      p.segment<4>(8).transpose();

  // Undo the normalizations: P = T2^-1 P' T3.
  Eigen::Matrix3d T2_inverse = Eigen::Matrix3d::Identity();
  T2_inverse.topLeftCorner<2, 2>() /= scale2D;
  T2_inverse.topRightCorner<2, 1>() = mean2D;
  Eigen::Matrix4d T3 = Eigen::Matrix4d::Identity();
  T3.topLeftCorner<3, 3>() *= scale3D;
  T3.topRightCorner<3, 1>() = -scale3D * mean3D;
  Eigen::Matrix<double, 3, 4> P = T2_inverse * P_normalized * T3;
  if (P.leftCols<3>().determinant() < 0.0) P = -P;

  // Nearest rotation to the left 3x3 block (up to its scale).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(P.leftCols<3>(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double scale = svd.singularValues().mean();
  if (!(scale > 0.0)) return;
  const Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  Rigid3d model(Eigen::Quaterniond(R).normalized(), P.col(3) / scale);
  Refine(points2D, points3D, &model);
  cam_from_world->push_back(model);
}

bool AbsolutePoseRefinementEstimator::Refine(const std::vector<X_t>& points2D,
                                             const std::vector<Y_t>& points3D,
                                             M_t* cam_from_world) {
  constexpr int kMaxNumIterations = 20;
  constexpr double kMaxDamping = 1e12;
  const size_t num_points = points2D.size();
  CHECK_EQ(num_points, points3D.size());
  if (num_points < 3) return false;

  Eigen::Quaterniond rotation = cam_from_world->rotation;
  Eigen::Vector3d translation = cam_from_world->translation;
  Eigen::Matrix3d R = rotation.toRotationMatrix();
  double cost = ReprojectionCost(points2D, points3D, R, translation);
  if (!std::isfinite(cost)) return false;
  double damping = 1e-4;

  for (int iteration = 0; iteration < kMaxNumIterations; ++iteration) {
    // Left perturbation of the camera frame: p' = exp([w]) p + d, so
    // dp/dw = -[p]_x and dp/dd = I.
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (size_t i = 0; i < num_points; ++i) {
      const Eigen::Vector3d p = R * points3D[i] + translation;
      if (p.z() <= kMinDepth) continue;
      const double inverse_depth = 1.0 / p.z();
      const double u = p.x() * inverse_depth, v = p.y() * inverse_depth;
      const Eigen::Vector3d du(inverse_depth, 0.0, -u * inverse_depth);
      const Eigen::Vector3d dv(0.0, inverse_depth, -v * inverse_depth);
      Eigen::Matrix<double, 2, 6> J;
      J.block<1, 3>(0, 0) = p.cross(du).transpose();
      J.block<1, 3>(0, 3) = du.transpose();
      J.block<1, 3>(1, 0) = p.cross(dv).transpose();
      J.block<1, 3>(1, 3) = dv.transpose();
      const Eigen::Vector2d r(u - points2D[i].x(), v - points2D[i].y());
      H.noalias() += J.transpose() * J;
      g.noalias() += J.transpose() * r;
    }

    bool improved = false;
    while (damping < kMaxDamping) {
      Eigen::Matrix<double, 6, 6> H_damped = H;
      H_damped.diagonal() += damping * H.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, 6, 1> step = H_damped.ldlt().solve(-g);
      if (!step.allFinite()) {
        damping *= 10.0;
        continue;
      }
      const Eigen::Quaterniond delta = QuaternionExp(step.head<3>());
      const Eigen::Quaterniond new_rotation = (delta * rotation).normalized();
      const Eigen::Vector3d new_translation = delta * translation + step.tail<3>();
      const Eigen::Matrix3d new_R = new_rotation.toRotationMatrix();
      const double new_cost = ReprojectionCost(points2D, points3D, new_R, new_translation);
      if (new_cost < cost) {
        const bool converged =
            cost - new_cost <= 1e-14 * cost || step.norm() <= 1e-12 * (1.0 + translation.norm());
        rotation = new_rotation;
        translation = new_translation;
        R = new_R;
        cost = new_cost;
        damping = std::max(1e-8, 0.1 * damping);
        improved = !converged;
        break;
      }
      damping *= 10.0;
    }
    if (!improved) break;
  }
  cam_from_world->rotation = rotation;
  cam_from_world->translation = translation;
  return true;
}

bool AbsolutePoseEstimationOptions::Check() const {
  CHECK_OPTION_NESTED(ransac_options);
  CHECK_OPTION_GE(min_num_inliers, 3);
  return true;
}

std::optional<AbsolutePoseResult> EstimateAbsolutePose(
    const AbsolutePoseEstimationOptions& options, const Camera& camera,
    const std::vector<Eigen::Vector2d>& points2D, const std::vector<Eigen::Vector3d>& points3D) {
  if (points2D.size() != points3D.size()) {
    ThrowError("EstimateAbsolutePose: ", points2D.size(), " points2D but ", points3D.size(),
               " points3D");
  }
  ThrowIfInvalid(options, "AbsolutePoseEstimationOptions (EstimateAbsolutePose)");
  std::vector<Eigen::Vector2d> points2D_normalized(points2D.size());
  for (size_t i = 0; i < points2D.size(); ++i) {
    points2D_normalized[i] = camera.CamFromImg(points2D[i]);
  }
  RANSACOptions ransac_options = options.ransac_options;
  ransac_options.max_error = camera.CamFromImgThreshold(options.ransac_options.max_error);
  LORANSAC<AbsolutePoseEstimator, AbsolutePoseRefinementEstimator> ransac(ransac_options);
  auto report = ransac.Estimate(points2D_normalized, points3D);
  if (!report.success || report.support.num_inliers < options.min_num_inliers) {
    return std::nullopt;
  }
  AbsolutePoseResult result;
  result.cam_from_world = report.model;
  result.inlier_mask = std::move(report.inlier_mask);
  result.num_inliers = report.support.num_inliers;
  result.num_trials = report.num_trials;
  return result;
}

}  // namespace anchorloc
