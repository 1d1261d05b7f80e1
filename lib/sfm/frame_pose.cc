#include "sfm/frame_pose.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <unordered_map>

#include <glog/logging.h>
#include <Eigen/Eigenvalues>

#include "estimators/absolute_pose.h"
#include "estimators/pose_refinement.h"
#include "estimators/triangulation.h"
#include "sfm/frame_triangulation.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// The final refinement: Cauchy loss at refine_loss_scale, at most 50
// iterations, stopping at a relative cost change of 1e-6 (Ceres' default, as
// COLMAP's pose refinement leaves it: far below the pixel noise).
AbsolutePoseRefinementOptions RefinementOptions(const FramePoseOptions& options) {
  AbsolutePoseRefinementOptions refinement;
  refinement.loss_function_scale = options.refine_loss_scale;
  refinement.max_num_iterations = 50;
  refinement.function_tolerance = 1e-6;
  return refinement;
}

}  // namespace

bool FramePoseOptions::Check() const {
  CHECK_OPTION_GT(max_error_px, 0);
  CHECK_OPTION_GE(min_num_inliers, 3);
  CHECK_OPTION_GT(min_inlier_ratio, 0);
  CHECK_OPTION_LE(min_inlier_ratio, 1);
  CHECK_OPTION_LE(min_num_trials, max_num_trials);
  CHECK_OPTION_GE(max_num_trials, 1);
  CHECK_OPTION_GT(refine_loss_scale, 0);
  return true;
}

std::optional<FramePoseEstimate> EstimateFramePose(const Camera& camera,
                                                   const std::vector<Eigen::Vector2d>& points2D,
                                                   const std::vector<Eigen::Vector3d>& points3D,
                                                   const FramePoseOptions& options) {
  ThrowIfInvalid(options, "FramePoseOptions");
  if (points2D.size() != points3D.size()) {
    ThrowError("EstimateFramePose: ", points2D.size(), " points2D but ", points3D.size(),
               " points3D");
  }
  if (points2D.size() < options.min_num_inliers) return std::nullopt;
  AbsolutePoseEstimationOptions ransac;
  ransac.ransac_options.max_error = options.max_error_px;
  ransac.ransac_options.min_inlier_ratio = options.min_inlier_ratio;
  ransac.ransac_options.min_num_trials = options.min_num_trials;
  ransac.ransac_options.max_num_trials = options.max_num_trials;
  ransac.ransac_options.random_seed = options.random_seed;
  ransac.min_num_inliers = options.min_num_inliers;
  std::optional<AbsolutePoseResult> result =
      EstimateAbsolutePose(ransac, camera, points2D, points3D);
  if (!result) return std::nullopt;

  FramePoseEstimate estimate;
  estimate.cam_from_world = result->cam_from_world;
  RefineAbsolutePose(RefinementOptions(options), result->inlier_mask, points2D, points3D, camera,
                     &estimate.cam_from_world);

  CountInliers(camera, points2D, points3D, options.max_error_px, &estimate);
  if (estimate.num_inliers < options.min_num_inliers) return std::nullopt;
  return estimate;
}

void CountInliers(const Camera& camera, const std::vector<Eigen::Vector2d>& points2D,
                  const std::vector<Eigen::Vector3d>& points3D, double max_error_px,
                  FramePoseEstimate* estimate) {
  estimate->inlier_mask.assign(points2D.size(), 0);
  estimate->num_inliers = 0;
  double error_sum = 0.0;
  for (size_t i = 0; i < points2D.size(); ++i) {
    const double error =
        CalculateReprojectionError(estimate->cam_from_world, camera, points2D[i], points3D[i]);
    if (error > max_error_px) continue;
    estimate->inlier_mask[i] = 1;
    ++estimate->num_inliers;
    error_sum += error;
  }
  estimate->mean_reproj_error_px =
      estimate->num_inliers == 0 ? 0.0 : error_sum / static_cast<double>(estimate->num_inliers);
}

bool RefineOnTrustedInliers(const Camera& camera, const std::vector<Eigen::Vector2d>& points2D,
                            const std::vector<Eigen::Vector3d>& points3D,
                            const std::vector<char>& trusted, size_t min_num_trusted,
                            const FramePoseOptions& options, FramePoseEstimate* estimate,
                            const std::vector<Eigen::Matrix2d>* sqrt_information) {
  if (points2D.size() != points3D.size() || trusted.size() != points2D.size() ||
      estimate->inlier_mask.size() != points2D.size() ||
      (sqrt_information != nullptr && sqrt_information->size() != points2D.size())) {
    ThrowError("RefineOnTrustedInliers: ", points2D.size(), " points2D, ", points3D.size(),
               " points3D, ", trusted.size(), " trust flags, ", estimate->inlier_mask.size(),
               " inlier flags");
  }
  // Two rounds: the trusted inliers under the first refined pose (the pose
  // came from another inlier set, e.g. RANSAC on the prior-gated subset) are
  // refined on once more.
  bool refined = false;
  std::vector<char> mask(points2D.size(), 0);
  for (int round = 0; round < 2; ++round) {
    size_t num_trusted = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
      const bool trusted_inlier = estimate->inlier_mask[i] && trusted[i];
      num_trusted += trusted_inlier ? 1 : 0;
      mask[i] = static_cast<char>(sqrt_information != nullptr ? estimate->inlier_mask[i] != 0
                                                              : trusted_inlier);
    }
    if (num_trusted < std::max<size_t>(min_num_trusted, 3)) break;
    Rigid3d cam_from_world = estimate->cam_from_world;
    if (!RefineAbsolutePose(RefinementOptions(options), mask, points2D, points3D, camera,
                            &cam_from_world, sqrt_information)) {
      break;
    }
    estimate->cam_from_world = cam_from_world;
    CountInliers(camera, points2D, points3D, options.max_error_px, estimate);
    refined = true;
  }
  return refined;
}

std::optional<FramePoseEstimate> EstimateTrustedPose(const Camera& camera,
                                                     const std::vector<Eigen::Vector2d>& points2D,
                                                     const std::vector<Eigen::Vector3d>& points3D,
                                                     const std::vector<char>& trusted,
                                                     size_t min_num_trusted,
                                                     const FramePoseOptions& options) {
  if (points2D.size() != points3D.size() || trusted.size() != points2D.size()) {
    ThrowError("EstimateTrustedPose: ", points2D.size(), " points2D, ", points3D.size(),
               " points3D, ", trusted.size(), " trust flags");
  }
  std::vector<Eigen::Vector2d> trusted2D;
  std::vector<Eigen::Vector3d> trusted3D;
  for (size_t i = 0; i < trusted.size(); ++i) {
    if (!trusted[i]) continue;
    trusted2D.push_back(points2D[i]);
    trusted3D.push_back(points3D[i]);
  }
  if (trusted2D.size() < std::max<size_t>(min_num_trusted, 3)) return std::nullopt;
  std::optional<FramePoseEstimate> estimate =
      EstimateFramePose(camera, trusted2D, trusted3D, options);
  if (!estimate) return std::nullopt;
  CountInliers(camera, points2D, points3D, options.max_error_px, &*estimate);
  return estimate;
}

size_t CountTrustedInliers(const FramePoseEstimate& estimate, const std::vector<char>& trusted) {
  CHECK_EQ(estimate.inlier_mask.size(), trusted.size());
  size_t count = 0;
  for (size_t i = 0; i < trusted.size(); ++i) {
    count += estimate.inlier_mask[i] && trusted[i] ? 1 : 0;
  }
  return count;
}

std::vector<size_t> CorrespondencesNearPrior(const Camera& camera, const Rigid3d& cam_from_world,
                                             const std::vector<Eigen::Vector2d>& points2D,
                                             const std::vector<Eigen::Vector3d>& points3D,
                                             double radius_px) {
  std::vector<size_t> indices;
  for (size_t i = 0; i < points2D.size(); ++i) {
    if (CalculateReprojectionError(cam_from_world, camera, points2D[i], points3D[i]) <= radius_px) {
      indices.push_back(i);
    }
  }
  return indices;
}

size_t LinkPoseInliers(Reconstruction* reconstruction, image_t image_id,
                       const std::vector<Correspondence2D3D>& correspondences,
                       const std::vector<char>& inlier_mask) {
  CHECK_EQ(correspondences.size(), inlier_mask.size());
  const Image& image = reconstruction->GetImage(image_id);
  const Camera& camera = reconstruction->GetCamera(image.camera_id);
  struct Link {
    point2D_t point2D_idx;
    point3D_t point3D_id;
    double error;
  };
  // One point per keypoint, then one keypoint per point, the best first.
  std::unordered_map<point2D_t, Link> by_keypoint;
  for (size_t i = 0; i < correspondences.size(); ++i) {
    if (!inlier_mask[i]) continue;
    const Correspondence2D3D& c = correspondences[i];
    if (image.points2D.at(c.point2D_idx).HasPoint3D()) continue;
    const double error =
        CalculateReprojectionError(image.cam_from_world, camera, image.points2D[c.point2D_idx].xy,
                                   reconstruction->GetPoint3D(c.point3D_id).xyz);
    const auto it = by_keypoint.find(c.point2D_idx);
    if (it == by_keypoint.end() || error < it->second.error) {
      by_keypoint[c.point2D_idx] = {c.point2D_idx, c.point3D_id, error};
    }
  }
  std::unordered_map<point3D_t, Link> by_point;
  for (const auto& [point2D_idx, link] : by_keypoint) {
    const auto it = by_point.find(link.point3D_id);
    if (it == by_point.end() || link.error < it->second.error ||
        (link.error == it->second.error && link.point2D_idx < it->second.point2D_idx)) {
      by_point[link.point3D_id] = link;
    }
  }
  // Link in keypoint order so that tracks do not depend on hashing.
  std::vector<std::pair<point2D_t, point3D_t>> links;
  for (const auto& [point3D_id, link] : by_point) links.emplace_back(link.point2D_idx, point3D_id);
  std::sort(links.begin(), links.end());
  size_t num_links = 0;
  for (const auto& [point2D_idx, point3D_id] : links) {
    if (TrackHasImage(reconstruction->GetPoint3D(point3D_id), image_id)) continue;
    reconstruction->AddObservation(point3D_id, {image_id, point2D_idx});
    ++num_links;
  }
  return num_links;
}

namespace {

// Jacobian (2x3) of the pixel of world point X under cam_from_world, by
// central differences in camera coordinates (the camera's own model,
// distortion included).
Eigen::Matrix<double, 2, 3> ProjectionJacobian(const Camera& camera, const Rigid3d& cam_from_world,
                                               const Eigen::Vector3d& point3D) {
  const Eigen::Vector3d in_cam = cam_from_world * point3D;
  const double step = 1e-6 * std::max(std::abs(in_cam.z()), 1e-3);
  Eigen::Matrix<double, 2, 3> jacobian_cam;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d plus = in_cam;
    Eigen::Vector3d minus = in_cam;
    plus[k] += step;
    minus[k] -= step;
    jacobian_cam.col(k) = (camera.ImgFromCam(plus) - camera.ImgFromCam(minus)) / (2.0 * step);
  }
  return jacobian_cam * cam_from_world.rotation.toRotationMatrix();
}

}  // namespace

std::optional<Eigen::Matrix3d> PointCovariance(const Reconstruction& model, const Point3D& point3D,
                                               const std::unordered_set<image_t>* images) {
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  int num_observations = 0;
  for (const TrackElement& element : point3D.track) {
    if (images != nullptr && images->count(element.image_id) == 0) continue;
    const Image& image = model.GetImage(element.image_id);
    if ((image.cam_from_world * point3D.xyz).z() <= 0) continue;
    const Eigen::Matrix<double, 2, 3> jacobian =
        ProjectionJacobian(model.GetCamera(image.camera_id), image.cam_from_world, point3D.xyz);
    information += jacobian.transpose() * jacobian;
    ++num_observations;
  }
  if (num_observations < 2) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(information);
  const Eigen::Vector3d eigenvalues = solver.eigenvalues();  // increasing
  if (!(eigenvalues[0] > 1e-12 * eigenvalues[2])) return std::nullopt;
  return solver.eigenvectors() * eigenvalues.cwiseInverse().asDiagonal() *
         solver.eigenvectors().transpose();
}

Eigen::Matrix2d ReprojectionSqrtInformation(const Camera& camera, const Rigid3d& cam_from_world,
                                            const Eigen::Vector3d& point3D,
                                            const std::optional<Eigen::Matrix3d>& covariance) {
  if (!covariance) return Eigen::Matrix2d::Zero();
  // Over the pixel noise's: the keypoint's and the point's (both scale with
  // the noise, which so cancels).
  const Eigen::Matrix<double, 2, 3> jacobian = ProjectionJacobian(camera, cam_from_world, point3D);
  const Eigen::Matrix2d residual_covariance =
      Eigen::Matrix2d::Identity() + jacobian * *covariance * jacobian.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(residual_covariance);
  return solver.eigenvectors() * solver.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() *
         solver.eigenvectors().transpose();
}

double MedianInlierDepth(const Reconstruction& reconstruction, const FramePoseEstimate& estimate,
                         const std::vector<Correspondence2D3D>& correspondences) {
  std::vector<double> depths;
  for (size_t i = 0; i < correspondences.size(); ++i) {
    if (!estimate.inlier_mask[i]) continue;
    depths.push_back(
        (estimate.cam_from_world * reconstruction.GetPoint3D(correspondences[i].point3D_id).xyz)
            .z());
  }
  if (depths.empty()) return 0.0;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return depths[depths.size() / 2];
}

}  // namespace anchorloc
