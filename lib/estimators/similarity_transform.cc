#include "estimators/similarity_transform.h"

#include <Eigen/Dense>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// Relative size of the second singular value of the cross-covariance below
// which the rotation is considered undetermined (collinear points).
constexpr double kDegenerateRatio = 1e-10;

void CheckSizes(const char* function, size_t num_src, size_t num_dst) {
  if (num_src != num_dst) {
    ThrowError(function, ": ", num_src, " source points but ", num_dst, " destination points");
  }
}

// Umeyama's solution; scale fixed to 1 when !estimate_scale.
std::optional<Sim3d> Umeyama(const std::vector<Eigen::Vector3d>& src,
                             const std::vector<Eigen::Vector3d>& dst, bool estimate_scale) {
  const size_t num_points = src.size();
  if (num_points < 3) return std::nullopt;
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < num_points; ++i) {
    mean_src += src[i];
    mean_dst += dst[i];
  }
  mean_src /= num_points;
  mean_dst /= num_points;

  // Cross-covariance Sigma_xy and source variance sigma_x^2.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double variance_src = 0.0;
  for (size_t i = 0; i < num_points; ++i) {
    const Eigen::Vector3d centered_src = src[i] - mean_src;
    covariance.noalias() += (dst[i] - mean_dst) * centered_src.transpose();
    variance_src += centered_src.squaredNorm();
  }
  covariance /= num_points;
  variance_src /= num_points;
  if (!(variance_src > 0.0)) return std::nullopt;

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d singular_values = svd.singularValues();
  if (!(singular_values[1] > kDegenerateRatio * singular_values[0])) {
    return std::nullopt;
  }
  // S = diag(1, 1, -1) when det(U) det(V) < 0 keeps R proper.
  Eigen::Vector3d S = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) {
    S[2] = -1.0;
  }
  const Eigen::Matrix3d R = svd.matrixU() * S.asDiagonal() * svd.matrixV().transpose();
  // c = tr(D S) / sigma_x^2.
  const double scale = estimate_scale ? singular_values.dot(S) / variance_src : 1.0;
  if (!(scale > 0.0)) return std::nullopt;
  const Eigen::Quaterniond rotation = Eigen::Quaterniond(R).normalized();
  return Sim3d(scale, rotation, mean_dst - scale * (rotation * mean_src));
}

template <typename Transform>
void SquaredDistances(const std::vector<Eigen::Vector3d>& src,
                      const std::vector<Eigen::Vector3d>& dst, const Transform& dst_from_src,
                      std::vector<double>* residuals) {
  residuals->resize(src.size());
  const Eigen::Matrix<double, 3, 4> matrix = dst_from_src.ToMatrix();
  for (size_t i = 0; i < src.size(); ++i) {
    (*residuals)[i] = (matrix * src[i].homogeneous() - dst[i]).squaredNorm();
  }
}

template <typename Estimator>
std::optional<RobustTransformResult<typename Estimator::M_t>> RunRobust(
    const char* function, const RANSACOptions& options, const std::vector<Eigen::Vector3d>& src,
    const std::vector<Eigen::Vector3d>& dst) {
  CheckSizes(function, src.size(), dst.size());
  ThrowIfInvalid(options, StrCat("RANSACOptions (", function, ")"));
  LORANSAC<Estimator, Estimator> ransac(options);
  auto report = ransac.Estimate(src, dst);
  if (!report.success) return std::nullopt;
  RobustTransformResult<typename Estimator::M_t> result;
  result.dst_from_src = report.model;
  result.inlier_mask = std::move(report.inlier_mask);
  result.num_inliers = report.support.num_inliers;
  result.num_trials = report.num_trials;
  return result;
}

}  // namespace

std::optional<Sim3d> EstimateSimilarityTransform(const std::vector<Eigen::Vector3d>& src,
                                                 const std::vector<Eigen::Vector3d>& dst) {
  CheckSizes("EstimateSimilarityTransform", src.size(), dst.size());
  return Umeyama(src, dst, /*estimate_scale=*/true);
}

std::optional<Rigid3d> EstimateRigidTransform(const std::vector<Eigen::Vector3d>& src,
                                              const std::vector<Eigen::Vector3d>& dst) {
  CheckSizes("EstimateRigidTransform", src.size(), dst.size());
  const std::optional<Sim3d> sim = Umeyama(src, dst, /*estimate_scale=*/false);
  if (!sim) return std::nullopt;
  return Rigid3d(sim->rotation, sim->translation);
}

void SimilarityTransformEstimator::Estimate(const std::vector<X_t>& src,
                                            const std::vector<Y_t>& dst, std::vector<M_t>* models) {
  models->clear();
  if (const auto sim = Umeyama(src, dst, true)) models->push_back(*sim);
}

void SimilarityTransformEstimator::Residuals(const std::vector<X_t>& src,
                                             const std::vector<Y_t>& dst, const M_t& dst_from_src,
                                             std::vector<double>* residuals) {
  SquaredDistances(src, dst, dst_from_src, residuals);
}

void RigidTransformEstimator::Estimate(const std::vector<X_t>& src, const std::vector<Y_t>& dst,
                                       std::vector<M_t>* models) {
  models->clear();
  if (const auto sim = Umeyama(src, dst, false)) {
    models->emplace_back(sim->rotation, sim->translation);
  }
}

void RigidTransformEstimator::Residuals(const std::vector<X_t>& src, const std::vector<Y_t>& dst,
                                        const M_t& dst_from_src, std::vector<double>* residuals) {
  SquaredDistances(src, dst, dst_from_src, residuals);
}

std::optional<RobustTransformResult<Sim3d>> EstimateSimilarityTransformRobust(
    const RANSACOptions& options, const std::vector<Eigen::Vector3d>& src,
    const std::vector<Eigen::Vector3d>& dst) {
  return RunRobust<SimilarityTransformEstimator>("EstimateSimilarityTransformRobust", options, src,
                                                 dst);
}

std::optional<RobustTransformResult<Rigid3d>> EstimateRigidTransformRobust(
    const RANSACOptions& options, const std::vector<Eigen::Vector3d>& src,
    const std::vector<Eigen::Vector3d>& dst) {
  return RunRobust<RigidTransformEstimator>("EstimateRigidTransformRobust", options, src, dst);
}

}  // namespace anchorloc
