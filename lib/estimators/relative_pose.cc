#include "estimators/relative_pose.h"

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/sphere_manifold.h>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "estimators/cost_functions.h"
#include "estimators/triangulation.h"
#include "geometry/epipolar.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// Hartley's normalization: the points' centroid to the origin and their mean
// distance from it to sqrt(2). Returns the 3x3 similarity applied.
Eigen::Matrix3d NormalizePoints(const std::vector<Eigen::Vector2d>& points,
                                std::vector<Eigen::Vector2d>* normalized) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& point : points) centroid += point;
  centroid /= static_cast<double>(points.size());
  double mean_distance = 0.0;
  for (const Eigen::Vector2d& point : points) mean_distance += (point - centroid).norm();
  mean_distance /= static_cast<double>(points.size());
  const double scale = mean_distance > 0.0 ? std::sqrt(2.0) / mean_distance : 1.0;
  Eigen::Matrix3d transform = Eigen::Matrix3d::Identity();
  transform(0, 0) = transform(1, 1) = scale;
  transform.block<2, 1>(0, 2) = -scale * centroid;
  normalized->resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) (*normalized)[i] = scale * (points[i] - centroid);
  return transform;
}

// Sampson error (normalized units) of one pair under E = [t]_x R, for the
// nonlinear refinement. Parameter blocks: rotation (4, Eigen x, y, z, w) and
// unit translation (3).
class SampsonCostFunctor {
 public:
  SampsonCostFunctor(const Eigen::Vector2d& point1, const Eigen::Vector2d& point2)
      : x1_(point1.homogeneous()), x2_(point2.homogeneous()) {}

  template <typename T>
  bool operator()(const T* const rotation_coeffs, const T* const translation_data,
                  T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(rotation_coeffs);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(translation_data);
    Eigen::Matrix<T, 3, 3> t_cross;
    t_cross << T(0), -t[2], t[1], t[2], T(0), -t[0], -t[1], t[0], T(0);
    const Eigen::Matrix<T, 3, 3> essential = t_cross * rotation.toRotationMatrix();
    const Eigen::Matrix<T, 3, 1> ex1 = essential * x1_.cast<T>();
    const Eigen::Matrix<T, 3, 1> etx2 = essential.transpose() * x2_.cast<T>();
    const T algebraic = x2_.cast<T>().dot(ex1);
    const T denominator = ex1[0] * ex1[0] + ex1[1] * ex1[1] + etx2[0] * etx2[0] + etx2[1] * etx2[1];
    residual[0] = algebraic / ceres::sqrt(denominator + T(1e-30));
    return true;
  }

 private:
  const Eigen::Vector3d x1_;
  const Eigen::Vector3d x2_;
};

// Refines cam2_from_cam1 (unit translation) on the masked pairs' Sampson
// errors, Cauchy loss at `loss_scale` (normalized units); false if Ceres
// finds no usable solution (the pose is then unchanged).
bool RefineRelativePose(const std::vector<Eigen::Vector2d>& points1,
                        const std::vector<Eigen::Vector2d>& points2, const std::vector<char>& mask,
                        double loss_scale, Rigid3d* cam2_from_cam1) {
  Eigen::Quaterniond rotation = cam2_from_cam1->rotation.normalized();
  Eigen::Vector3d translation = cam2_from_cam1->translation.normalized();
  ceres::Problem problem;
  ceres::LossFunction* loss = new ceres::CauchyLoss(loss_scale);
  for (size_t i = 0; i < points1.size(); ++i) {
    if (!mask[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SampsonCostFunctor, 1, 4, 3>(
                                 new SampsonCostFunctor(points1[i], points2[i])),
                             loss, rotation.coeffs().data(), translation.data());
  }
  if (problem.NumResidualBlocks() < 5) return false;
  problem.SetManifold(rotation.coeffs().data(), new ceres::EigenQuaternionManifold);
  problem.SetManifold(translation.data(), new ceres::SphereManifold<3>);
  const ceres::Solver::Options solver_options = SmallProblemSolverOptions(50);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable() || !rotation.coeffs().allFinite() || !translation.allFinite()) {
    return false;
  }
  cam2_from_cam1->rotation = rotation.normalized();
  cam2_from_cam1->translation = translation.normalized();
  return true;
}

// True if the pair triangulates (DLT) in front of camera 1 at the origin and
// of `cam2`.
bool InFrontOfBoth(const Matrix3x4d& cam2, const Eigen::Vector2d& point1,
                   const Eigen::Vector2d& point2) {
  const Matrix3x4d cam1 = Matrix3x4d::Identity();
  const std::optional<Eigen::Vector3d> point = TriangulateTwoViewDLT(cam1, cam2, point1, point2);
  return point && HasPositiveDepth(cam1, *point) && HasPositiveDepth(cam2, *point);
}

// Marks the pairs within the squared Sampson threshold of E(pose) whose
// point lies in front of both cameras; returns their number.
size_t MarkInliersInFront(const Rigid3d& cam2_from_cam1,
                          const std::vector<Eigen::Vector2d>& points1,
                          const std::vector<Eigen::Vector2d>& points2, double max_squared_error,
                          std::vector<char>* mask) {
  const Eigen::Matrix3d essential = EssentialMatrixFromRelativePose(cam2_from_cam1);
  const Matrix3x4d cam2 = cam2_from_cam1.ToMatrix();
  mask->assign(points1.size(), 0);
  size_t count = 0;
  for (size_t i = 0; i < points1.size(); ++i) {
    if (SampsonSquaredError(essential, points1[i], points2[i]) > max_squared_error) continue;
    if (InFrontOfBoth(cam2, points1[i], points2[i])) {
      (*mask)[i] = 1;
      ++count;
    }
  }
  return count;
}

}  // namespace

void EssentialMatrixEightPointEstimator::Estimate(const std::vector<X_t>& points1,
                                                  const std::vector<Y_t>& points2,
                                                  std::vector<M_t>* models) {
  models->clear();
  if (points1.size() != points2.size() || points1.size() < kMinNumSamples) return;
  std::vector<Eigen::Vector2d> normalized1, normalized2;
  const Eigen::Matrix3d transform1 = NormalizePoints(points1, &normalized1);
  const Eigen::Matrix3d transform2 = NormalizePoints(points2, &normalized2);
  // One row a pair: x2^T E x1 = sum_ij x2_i E_ij x1_j, E row-major.
  Eigen::Matrix<double, Eigen::Dynamic, 9> design(points1.size(), 9);
  for (size_t k = 0; k < points1.size(); ++k) {
    const Eigen::Vector3d x1 = normalized1[k].homogeneous();
    const Eigen::Vector3d x2 = normalized2[k].homogeneous();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) design(static_cast<Eigen::Index>(k), 3 * i + j) = x2[i] * x1[j];
    }
  }
  // The null vector: the eigenvector of the smallest eigenvalue of A^T A
  // (cheaper than the SVD of A for many pairs; the normalization keeps it
  // well conditioned).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> solver(design.transpose() *
                                                                          design);
  if (solver.info() != Eigen::Success) return;
  const Eigen::Matrix<double, 9, 1> e = solver.eigenvectors().col(0);
  const Eigen::Matrix3d normalized_essential =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(e.data());
  const Eigen::Matrix3d essential = transform2.transpose() * normalized_essential * transform1;
  if (!essential.allFinite()) return;
  // The nearest essential matrix: two equal singular values and a zero one.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(essential, Eigen::ComputeFullU | Eigen::ComputeFullV);
  models->push_back(svd.matrixU() * Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal() *
                    svd.matrixV().transpose());
}

void EssentialMatrixEightPointEstimator::Residuals(const std::vector<X_t>& points1,
                                                   const std::vector<Y_t>& points2,
                                                   const M_t& essential,
                                                   std::vector<double>* residuals) {
  residuals->resize(points1.size());
  for (size_t i = 0; i < points1.size(); ++i) {
    (*residuals)[i] = SampsonSquaredError(essential, points1[i], points2[i]);
  }
}

void DecomposeEssentialMatrix(const Eigen::Matrix3d& essential, Eigen::Matrix3d* rotation1,
                              Eigen::Matrix3d* rotation2, Eigen::Vector3d* translation) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(essential, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  Eigen::Matrix3d v = svd.matrixV();
  // E is defined up to sign: make U and V rotations.
  if (u.determinant() < 0) u = -u;
  if (v.determinant() < 0) v = -v;
  Eigen::Matrix3d w;
  w << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  *rotation1 = u * w * v.transpose();
  *rotation2 = u * w.transpose() * v.transpose();
  *translation = u.col(2).normalized();
}

std::optional<Rigid3d> PoseFromEssentialMatrix(const Eigen::Matrix3d& essential,
                                               const std::vector<Eigen::Vector2d>& points1,
                                               const std::vector<Eigen::Vector2d>& points2,
                                               const std::vector<char>& mask,
                                               size_t* num_in_front) {
  CHECK_EQ(points1.size(), points2.size());
  CHECK_EQ(points1.size(), mask.size());
  Eigen::Matrix3d rotation1, rotation2;
  Eigen::Vector3d translation;
  DecomposeEssentialMatrix(essential, &rotation1, &rotation2, &translation);
  std::optional<Rigid3d> best;
  size_t best_count = 0;
  for (const Eigen::Matrix3d* rotation : {&rotation1, &rotation2}) {
    for (const double sign : {1.0, -1.0}) {
      const Rigid3d pose(Eigen::Quaterniond(*rotation), sign * translation);
      const Matrix3x4d cam2 = pose.ToMatrix();
      size_t count = 0;
      for (size_t i = 0; i < points1.size(); ++i) {
        if (mask[i] && InFrontOfBoth(cam2, points1[i], points2[i])) ++count;
      }
      if (count > best_count) {
        best_count = count;
        best = pose;
      }
    }
  }
  if (num_in_front != nullptr) *num_in_front = best_count;
  return best;
}

bool RelativePoseOptions::Check() const {
  CHECK_OPTION_GT(max_error_px, 0.0);
  CHECK_OPTION_GE(min_num_inliers, 8);
  CHECK_OPTION_GT(min_inlier_ratio, 0.0);
  CHECK_OPTION_LE(min_inlier_ratio, 1.0);
  CHECK_OPTION_GE(max_num_trials, 1);
  CHECK_OPTION_LE(min_num_trials, max_num_trials);
  return true;
}

std::optional<RelativePoseResult> EstimateRelativePose(
    const RelativePoseOptions& options, const Camera& camera1, const Camera& camera2,
    const std::vector<Eigen::Vector2d>& points1, const std::vector<Eigen::Vector2d>& points2) {
  if (points1.size() != points2.size()) {
    ThrowError("EstimateRelativePose: ", points1.size(), " points in view 1 but ", points2.size(),
               " in view 2");
  }
  ThrowIfInvalid(options, "RelativePoseOptions (EstimateRelativePose)");
  if (points1.size() < options.min_num_inliers) return std::nullopt;
  std::vector<Eigen::Vector2d> normalized1(points1.size()), normalized2(points2.size());
  for (size_t i = 0; i < points1.size(); ++i) {
    normalized1[i] = camera1.CamFromImg(points1[i]);
    normalized2[i] = camera2.CamFromImg(points2[i]);
  }
  RANSACOptions ransac_options;
  // The Sampson error is in normalized units in both views: the threshold of
  // the mean of the two focal lengths.
  ransac_options.max_error = 0.5 * (camera1.CamFromImgThreshold(options.max_error_px) +
                                    camera2.CamFromImgThreshold(options.max_error_px));
  ransac_options.min_inlier_ratio = options.min_inlier_ratio;
  ransac_options.min_num_trials = options.min_num_trials;
  ransac_options.max_num_trials = options.max_num_trials;
  ransac_options.random_seed = options.random_seed;
  LORANSAC<EssentialMatrixEightPointEstimator, EssentialMatrixEightPointEstimator> ransac(
      ransac_options);
  auto report = ransac.Estimate(normalized1, normalized2);
  if (!report.success || report.support.num_inliers < options.min_num_inliers) {
    return std::nullopt;
  }
  size_t num_in_front = 0;
  const std::optional<Rigid3d> pose = PoseFromEssentialMatrix(
      report.model, normalized1, normalized2, report.inlier_mask, &num_in_front);
  if (!pose || num_in_front < options.min_num_inliers) return std::nullopt;
  // The pose refined on the inliers' Sampson errors (the eight-point
  // estimate is algebraic), then the inliers in front of both cameras under
  // it, twice (the refined pose may gain inliers).
  RelativePoseResult result;
  result.cam2_from_cam1 = *pose;
  const double max_squared_error = ransac_options.max_error * ransac_options.max_error;
  std::vector<char> mask;
  MarkInliersInFront(result.cam2_from_cam1, normalized1, normalized2, max_squared_error, &mask);
  for (int round = 0; round < 2; ++round) {
    Rigid3d refined = result.cam2_from_cam1;
    if (!RefineRelativePose(normalized1, normalized2, mask, ransac_options.max_error, &refined)) {
      break;
    }
    result.cam2_from_cam1 = refined;
    MarkInliersInFront(result.cam2_from_cam1, normalized1, normalized2, max_squared_error, &mask);
  }
  result.essential = EssentialMatrixFromRelativePose(result.cam2_from_cam1);
  result.inlier_mask = std::move(mask);
  for (const char inlier : result.inlier_mask) result.num_inliers += inlier ? 1 : 0;
  if (result.num_inliers < options.min_num_inliers) return std::nullopt;
  return result;
}

}  // namespace anchorloc
