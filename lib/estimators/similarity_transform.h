// 3D similarity and rigid transforms between point sets: closed-form least
// squares (Umeyama) plain and inside LO-RANSAC.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "estimators/ransac.h"
#include "geometry/rigid3.h"
#include "geometry/sim3.h"

namespace anchorloc {

// Least-squares dst_from_src minimising sum |dst_i - (s R src_i + t)|^2:
// Umeyama, "Least-Squares Estimation of Transformation Parameters Between Two
// Point Patterns", IEEE TPAMI 13(4), 1991. R is a proper rotation even when
// the best orthogonal fit is a reflection. Throws anchorloc::Error if the
// sizes differ; nullopt for fewer than 3 pairs or a degenerate configuration
// (all src points coincident or collinear, so the rotation is not unique).
std::optional<Sim3d> EstimateSimilarityTransform(const std::vector<Eigen::Vector3d>& src,
                                                 const std::vector<Eigen::Vector3d>& dst);

// As EstimateSimilarityTransform with the scale fixed to 1.
std::optional<Rigid3d> EstimateRigidTransform(const std::vector<Eigen::Vector3d>& src,
                                              const std::vector<Eigen::Vector3d>& dst);

// RANSAC estimator (concept in estimators/ransac.h): Umeyama on 3 or more
// pairs; residual = squared distance |dst - M * src|. Non-minimal too, so it
// also serves as its own local estimator.
struct SimilarityTransformEstimator {
  static const int kMinNumSamples = 3;
  using X_t = Eigen::Vector3d;  // src point.
  using Y_t = Eigen::Vector3d;  // dst point.
  using M_t = Sim3d;            // dst_from_src.
  static void Estimate(const std::vector<X_t>& src, const std::vector<Y_t>& dst,
                       std::vector<M_t>* models);
  static void Residuals(const std::vector<X_t>& src, const std::vector<Y_t>& dst,
                        const M_t& dst_from_src, std::vector<double>* residuals);
};

// The rigid (scale 1) counterpart of SimilarityTransformEstimator.
struct RigidTransformEstimator {
  static const int kMinNumSamples = 3;
  using X_t = Eigen::Vector3d;
  using Y_t = Eigen::Vector3d;
  using M_t = Rigid3d;
  static void Estimate(const std::vector<X_t>& src, const std::vector<Y_t>& dst,
                       std::vector<M_t>* models);
  static void Residuals(const std::vector<X_t>& src, const std::vector<Y_t>& dst,
                        const M_t& dst_from_src, std::vector<double>* residuals);
};

// Result of a robust fit: the transform and which pairs support it.
template <typename Transform>
struct RobustTransformResult {
  Transform dst_from_src;
  std::vector<char> inlier_mask;  // != 0 for pairs within max_error.
  size_t num_inliers = 0;
  size_t num_trials = 0;
};

// LO-RANSAC over Umeyama; options.max_error is a distance in dst units.
// Throws anchorloc::Error if the sizes differ or the options are invalid;
// nullopt if RANSAC finds no model with 3 inliers.
std::optional<RobustTransformResult<Sim3d>> EstimateSimilarityTransformRobust(
    const RANSACOptions& options, const std::vector<Eigen::Vector3d>& src,
    const std::vector<Eigen::Vector3d>& dst);

// The rigid (scale 1) counterpart of EstimateSimilarityTransformRobust.
std::optional<RobustTransformResult<Rigid3d>> EstimateRigidTransformRobust(
    const RANSACOptions& options, const std::vector<Eigen::Vector3d>& src,
    const std::vector<Eigen::Vector3d>& dst);

}  // namespace anchorloc
