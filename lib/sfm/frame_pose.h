// Absolute pose of one frame from its 2D-3D correspondences: P3P in
// LO-RANSAC (Persson & Nordberg 2018; Chum et al. 2003) with a robust Ceres
// refinement (estimators/absolute_pose.h, pose_refinement.h), then the
// inliers recounted in pixels under the refined pose.
#pragma once

#include <optional>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "scene/camera.h"
#include "scene/reconstruction.h"
#include "sfm/correspondences.h"

namespace anchorloc {

struct FramePoseOptions {
  // RANSAC inlier threshold on the reprojection error, pixels.
  double max_error_px = 8.0;
  // Fewest inliers (after refinement) for a pose to be accepted.
  size_t min_num_inliers = 30;
  // Worst inlier ratio RANSAC plans its trials for, in (0, 1].
  double min_inlier_ratio = 0.1;
  // Bounds on RANSAC trials.
  size_t min_num_trials = 50;
  size_t max_num_trials = 5000;
  // Sampler seed (fixed: runs are repeatable).
  int64_t random_seed = 0;
  // Scale (pixels) of the Cauchy loss of the final refinement.
  double refine_loss_scale = 1.0;

  bool Check() const;
};

// An accepted pose.
struct FramePoseEstimate {
  Rigid3d cam_from_world;
  std::vector<char> inlier_mask;  // per correspondence, under the refined pose
  size_t num_inliers = 0;
  double mean_reproj_error_px = 0;  // over the inliers
};

// Pose of `camera` seeing points3D[i] at pixels points2D[i]; nullopt if RANSAC
// fails or fewer than min_num_inliers remain. Throws anchorloc::Error on
// invalid options or differing sizes.
std::optional<FramePoseEstimate> EstimateFramePose(const Camera& camera,
                                                   const std::vector<Eigen::Vector2d>& points2D,
                                                   const std::vector<Eigen::Vector3d>& points3D,
                                                   const FramePoseOptions& options);

// Refines an accepted pose again on its inliers among the correspondences
// `trusted` marks (1: a point of the frozen reference), if they number at
// least min_num_trusted, and recounts the inliers over all correspondences;
// a second round refines on the trusted inliers of the refined pose.
// Points triangulated from the video carry the errors of the poses they came
// from; where the reference alone holds the frame, they must not pull it.
// With `sqrt_information` (one 2x2 matrix a correspondence, or null), every
// inlier refines, each weighted by its matrix (a zero matrix: not at all);
// the trusted inliers still decide whether the pose is held.
// Returns false (estimate unchanged) if the first round finds fewer than
// min_num_trusted trusted inliers or its refinement fails. Throws
// anchorloc::Error on differing sizes.
bool RefineOnTrustedInliers(const Camera& camera, const std::vector<Eigen::Vector2d>& points2D,
                            const std::vector<Eigen::Vector3d>& points3D,
                            const std::vector<char>& trusted, size_t min_num_trusted,
                            const FramePoseOptions& options, FramePoseEstimate* estimate,
                            const std::vector<Eigen::Matrix2d>* sqrt_information = nullptr);

// Covariance of a 3D point triangulated from its track, relative to the
// keypoints' pixel noise: every observation with the same noise, its image's
// pose taken as exact, to first order (Hartley & Zisserman, "Multiple View
// Geometry", 2nd ed., Sec. 5.2). nullopt if fewer than two observations lie
// in front of their cameras or they leave the point's depth unknown. With
// `images`, only the observations in those images count.
std::optional<Eigen::Matrix3d> PointCovariance(const Reconstruction& model, const Point3D& point3D,
                                               const std::unordered_set<image_t>* images = nullptr);

// Square-root information of the reprojection error of point3D (with that
// covariance; nullopt: unknown) in `camera` at cam_from_world, relative to
// the pixel noise: the keypoint's noise plus the point's, projected. A well
// triangulated point gets nearly the identity, one seen along a short
// baseline little weight along its depth's image, an unknown one zero. The
// weighted residual stays in pixels.
Eigen::Matrix2d ReprojectionSqrtInformation(const Camera& camera, const Rigid3d& cam_from_world,
                                            const Eigen::Vector3d& point3D,
                                            const std::optional<Eigen::Matrix3d>& covariance);

// Sets the inlier mask, count and mean error of `estimate` from its pose:
// the correspondences reprojecting within max_error_px.
void CountInliers(const Camera& camera, const std::vector<Eigen::Vector2d>& points2D,
                  const std::vector<Eigen::Vector3d>& points3D, double max_error_px,
                  FramePoseEstimate* estimate);

// The pose RANSAC and refinement find on the correspondences `trusted` marks
// alone, if they number at least min_num_trusted and the pose has
// options.min_num_inliers inliers among them; its inlier mask, count and mean
// error then cover all correspondences. Throws on differing sizes.
std::optional<FramePoseEstimate> EstimateTrustedPose(const Camera& camera,
                                                     const std::vector<Eigen::Vector2d>& points2D,
                                                     const std::vector<Eigen::Vector3d>& points3D,
                                                     const std::vector<char>& trusted,
                                                     size_t min_num_trusted,
                                                     const FramePoseOptions& options);

// The inliers of `estimate` that `trusted` marks (sizes must agree).
size_t CountTrustedInliers(const FramePoseEstimate& estimate, const std::vector<char>& trusted);

// Indices of the correspondences whose 3D point projects (in front of the
// camera) within radius_px of its keypoint under cam_from_world: the ones a
// pose prior supports.
std::vector<size_t> CorrespondencesNearPrior(const Camera& camera, const Rigid3d& cam_from_world,
                                             const std::vector<Eigen::Vector2d>& points2D,
                                             const std::vector<Eigen::Vector3d>& points3D,
                                             double radius_px);

// Links the inlier keypoints of a registered image to their 3D points; a 3D
// point takes at most one keypoint (the one reprojecting best) and none if
// it already has an observation in the image. Returns the links made.
size_t LinkPoseInliers(Reconstruction* reconstruction, image_t image_id,
                       const std::vector<Correspondence2D3D>& correspondences,
                       const std::vector<char>& inlier_mask);

// Median depth under estimate's pose of the points of its inlier
// correspondences (inlier_mask in the order of `correspondences`); 0 if none.
double MedianInlierDepth(const Reconstruction& reconstruction, const FramePoseEstimate& estimate,
                         const std::vector<Correspondence2D3D>& correspondences);

}  // namespace anchorloc
