#include "estimators/pure_rotation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "estimators/ransac.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

void RotationKabschEstimator::Estimate(const std::vector<X_t>& bearings1,
                                       const std::vector<Y_t>& bearings2,
                                       std::vector<M_t>* models) {
  models->clear();
  if (bearings1.size() < kMinNumSamples || bearings1.size() != bearings2.size()) return;
  // R maximises sum y_i^T R x_i: with H = sum y_i x_i^T = U S V^T,
  // R = U diag(1, 1, det(U V^T)) V^T.
  Eigen::Matrix3d correlation = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < bearings1.size(); ++i) {
    correlation += bearings2[i] * bearings1[i].transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(correlation,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Two parallel bearings (or fewer than two distinct) leave a rotation
  // about them free.
  if (svd.singularValues()(1) < 1e-12 * std::max(1.0, svd.singularValues()(0))) return;
  Eigen::Matrix3d sign = Eigen::Matrix3d::Identity();
  sign(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  models->push_back(svd.matrixU() * sign * svd.matrixV().transpose());
}

void RotationKabschEstimator::Residuals(const std::vector<X_t>& bearings1,
                                        const std::vector<Y_t>& bearings2, const M_t& rotation,
                                        std::vector<double>* residuals) {
  residuals->resize(bearings1.size());
  for (size_t i = 0; i < bearings1.size(); ++i) {
    (*residuals)[i] = (bearings2[i] - rotation * bearings1[i]).squaredNorm();
  }
}

bool PureRotationOptions::Check() const {
  CHECK_OPTION_GT(max_error_px, 0.0);
  CHECK_OPTION_GE(min_num_inliers, 2);
  CHECK_OPTION_GE(min_inlier_share, 0.0);
  CHECK_OPTION_LE(min_inlier_share, 1.0);
  CHECK_OPTION_GT(min_inlier_ratio, 0.0);
  CHECK_OPTION_LE(min_inlier_ratio, 1.0);
  CHECK_OPTION_GE(max_num_trials, 1);
  return true;
}

std::optional<PureRotationResult> EstimatePureRotation(
    const PureRotationOptions& options, const Camera& camera1, const Camera& camera2,
    const std::vector<Eigen::Vector2d>& points1, const std::vector<Eigen::Vector2d>& points2) {
  if (points1.size() != points2.size()) {
    ThrowError("EstimatePureRotation: ", points1.size(), " points in view 1 but ", points2.size(),
               " in view 2");
  }
  ThrowIfInvalid(options, "PureRotationOptions (EstimatePureRotation)");
  if (points1.size() < options.min_num_inliers) return std::nullopt;
  std::vector<Eigen::Vector3d> bearings1(points1.size()), bearings2(points2.size());
  for (size_t i = 0; i < points1.size(); ++i) {
    bearings1[i] = camera1.CamFromImg(points1[i]).homogeneous().normalized();
    bearings2[i] = camera2.CamFromImg(points2[i]).homogeneous().normalized();
  }
  RANSACOptions ransac_options;
  // The chord between unit bearings is about their angle: the pixel
  // threshold over the mean focal length.
  ransac_options.max_error = 0.5 * (camera1.CamFromImgThreshold(options.max_error_px) +
                                    camera2.CamFromImgThreshold(options.max_error_px));
  ransac_options.min_inlier_ratio = options.min_inlier_ratio;
  ransac_options.max_num_trials = options.max_num_trials;
  ransac_options.random_seed = options.random_seed;
  LORANSAC<RotationKabschEstimator, RotationKabschEstimator> ransac(ransac_options);
  auto report = ransac.Estimate(bearings1, bearings2);
  if (!report.success) return std::nullopt;
  PureRotationResult result;
  result.cam2_from_cam1 = report.model;
  result.inlier_mask = std::move(report.inlier_mask);
  result.num_inliers = report.support.num_inliers;
  if (result.num_inliers < options.min_num_inliers ||
      static_cast<double>(result.num_inliers) <
          options.min_inlier_share * static_cast<double>(points1.size())) {
    return std::nullopt;
  }
  return result;
}

}  // namespace anchorloc
