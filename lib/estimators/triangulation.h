// Triangulation of a 3D point from two or more calibrated views: linear DLT
// initialization, Gauss-Newton refinement of the reprojection error, and the
// angle / depth / reprojection checks that decide whether a point is kept.
//
// Algorithms: Hartley & Zisserman, "Multiple View Geometry in Computer
// Vision", 2nd ed., Sec. 12.2 (homogeneous DLT) and Sec. 12.4 (minimizing the
// geometric error); the multi-view DLT sums the per-view projectors
// (I - x x^T) P as COLMAP 3.8 does (src/base/triangulation.cc).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "scene/camera.h"
#include "scene/point3d.h"
#include "scene/reconstruction.h"

namespace anchorloc {

// 3x4 matrix [R | t] of a cam_from_world pose, as the DLT consumes it.
using Matrix3x4d = Eigen::Matrix<double, 3, 4>;

// Two-view DLT from normalized image points (x/z, y/z) seen by two
// cam_from_world matrices; nullopt if the solution is at infinity (the
// homogeneous coordinate vanishes) or the inputs are not finite.
std::optional<Eigen::Vector3d> TriangulateTwoViewDLT(const Matrix3x4d& cam1_from_world,
                                                     const Matrix3x4d& cam2_from_world,
                                                     const Eigen::Vector2d& point1_normalized,
                                                     const Eigen::Vector2d& point2_normalized);

// Multi-view DLT (>= 2 views) minimizing the sum of squared distances of the
// homogeneous point from the back-projected rays; nullopt as above or if the
// two vectors differ in size or hold fewer than two views.
std::optional<Eigen::Vector3d> TriangulateMultiViewDLT(
    const std::vector<Matrix3x4d>& cams_from_world,
    const std::vector<Eigen::Vector2d>& points_normalized);

// Gauss-Newton refinement of a point minimizing
//   sum_i weights[i]^2 * || points_normalized[i] - pi(cams_from_world[i] X) ||^2
// where pi is the pinhole projection (x/z, y/z). With weights = focal lengths
// in pixels this is the pixel reprojection error of undistorted cameras.
// Stops after max_iterations or when a step is below 1e-12 relative to the
// point; never returns a point with a higher cost than the start. Throws
// anchorloc::Error if the vector sizes disagree.
// @param weights one positive weight per view (empty = all 1).
// @return the refined point.
Eigen::Vector3d RefineTriangulatedPoint(const std::vector<Matrix3x4d>& cams_from_world,
                                        const std::vector<Eigen::Vector2d>& points_normalized,
                                        const std::vector<double>& weights,
                                        const Eigen::Vector3d& point3D, int max_iterations);

// Angle in radians between the rays from two projection centers to a point,
// folded into [0, pi/2] (near-parallel and near-opposite rays are both
// unstable); 0 if the point coincides with a center.
double CalculateTriangulationAngle(const Eigen::Vector3d& proj_center1,
                                   const Eigen::Vector3d& proj_center2,
                                   const Eigen::Vector3d& point3D);

// True if the point lies strictly in front of the camera (z > 0 in camera
// coordinates).
bool HasPositiveDepth(const Matrix3x4d& cam_from_world, const Eigen::Vector3d& point3D);

// How TriangulatePoint initializes, refines and accepts a point.
struct TriangulationOptions {
  // Minimum triangulation angle in degrees: the largest angle over all pairs
  // of views must reach it.
  double min_tri_angle_deg = 1.5;

  // Maximum reprojection error in pixels, checked in every view with the
  // view's Camera (its full model, including distortion).
  double max_reproj_error_px = 4.0;

  // Whether to refine the DLT solution by Gauss-Newton.
  bool refine = true;

  // Maximum Gauss-Newton iterations of the refinement.
  int max_refinement_iterations = 20;

  // True if every field is in its valid range (angle in [0, 90), error > 0,
  // iterations >= 0).
  bool Check() const;
};

// One view of a point to triangulate: the pose, the camera (not owned; must
// outlive the call) and the observed pixel.
struct TriangulationObservation {
  Rigid3d cam_from_world;
  const Camera* camera = nullptr;
  Eigen::Vector2d point2D = Eigen::Vector2d::Zero();  // pixels
};

// Triangulates one point from >= 2 observations: multi-view DLT on the
// normalized points, optional refinement weighted by each camera's mean focal
// length, then the checks of `options` (angle, positive depth in all views,
// reprojection error in all views). Returns nullopt if any step fails or
// there are fewer than two observations. Throws anchorloc::Error if
// options.Check() fails or an observation has no camera.
std::optional<Eigen::Vector3d> TriangulatePoint(
    const std::vector<TriangulationObservation>& observations, const TriangulationOptions& options);

// TriangulatePoint on the observations of a track in `reconstruction` (its
// images' poses, cameras and keypoints). Throws anchorloc::Error if an image
// is missing or a keypoint index is out of range.
std::optional<Eigen::Vector3d> TriangulateTrack(const Reconstruction& reconstruction,
                                                const std::vector<TrackElement>& track,
                                                const TriangulationOptions& options);

// Largest pairwise triangulation angle in radians over all pairs of poses.
double MaxTriangulationAngle(const std::vector<Rigid3d>& cams_from_world,
                             const Eigen::Vector3d& point3D);

// Pixel reprojection error of a point in one view (infinite if the point is
// not in front of the camera).
double CalculateReprojectionError(const Rigid3d& cam_from_world, const Camera& camera,
                                  const Eigen::Vector2d& point2D, const Eigen::Vector3d& point3D);

}  // namespace anchorloc
