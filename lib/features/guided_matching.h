// Descriptor matching guided by known (or prior) camera poses: 3D points
// projected into a frame and matched only to nearby keypoints, keypoints of two
// posed frames matched only along epipolar lines (as COLMAP's guided matcher,
// Schoenberger & Frahm 2016, "Structure-from-Motion Revisited", CVPR), and the
// two-view check of matches under the epipolar constraint.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "features/keypoint_grid.h"
#include "features/types.h"
#include "geometry/rigid3.h"
#include "scene/camera.h"

namespace anchorloc {

// Options of the guided matchers. Descriptor distances are angles in radians
// as in FeatureMatchingOptions.
struct GuidedMatchingOptions {
  // Radius (pixels) around a projected 3D point searched for keypoints.
  double search_radius = 20.0;
  // Maximum Sampson error (undistorted pixels) of an epipolar-guided match.
  double max_epipolar_error = 4.0;
  // Maximum ratio of best to second-best distance among the candidates.
  double max_ratio = 0.8;
  // Maximum distance (radians) of a match to its best candidate.
  double max_distance = 0.7;
  // Keep a match only if it is also the best (passing both tests) among the
  // candidates of the keypoint in the other direction.
  bool cross_check = true;
  // Worker threads of the epipolar-guided matcher; <= 0 uses all.
  int num_threads = -1;

  // True if the radius and error are positive, 0 < max_ratio <= 1 and
  // max_distance > 0.
  bool Check() const;
};

// A 2D-3D correspondence: point_idx indexes the 3D points given to the
// matcher, point2D_idx the frame's keypoints.
struct Point3DMatch {
  uint32_t point_idx = 0;
  point2D_t point2D_idx = kInvalidPoint2DIdx;
  bool operator==(const Point3DMatch& other) const {
    return point_idx == other.point_idx && point2D_idx == other.point2D_idx;
  }
};

// Projects each 3D point (in front of the camera) with the prior pose and
// matches its descriptor to the keypoints within search_radius of the
// projection, ratio test among those candidates; with cross_check the
// keypoint's best point among the points projecting within the radius of it
// must be the same one (and pass the tests).
// @param points3D, point_descriptors  world points and one descriptor each.
// @param keypoints, descriptors  the frame's keypoints (pixels) and descriptors.
// @return matches in increasing point_idx. Throws anchorloc::Error on
//   invalid options or mismatched sizes.
std::vector<Point3DMatch> MatchProjectedPoints(const Camera& camera, const Rigid3d& cam_from_world,
                                               const std::vector<Eigen::Vector3d>& points3D,
                                               const FeatureDescriptors& point_descriptors,
                                               const KeypointGrid& keypoints,
                                               const FeatureDescriptors& descriptors,
                                               const GuidedMatchingOptions& options);

// MatchProjectedPoints with the keypoint grid built here (cell size =
// search_radius) from the frame's keypoints (pixels).
std::vector<Point3DMatch> MatchProjectedPoints(const Camera& camera, const Rigid3d& cam_from_world,
                                               const std::vector<Eigen::Vector3d>& points3D,
                                               const FeatureDescriptors& point_descriptors,
                                               const std::vector<Eigen::Vector2d>& keypoints,
                                               const FeatureDescriptors& descriptors,
                                               const GuidedMatchingOptions& options);

// The epipolar geometry of two posed frames in undistorted pixels (keypoints
// mapped through CamFromImg and then each camera's pinhole focal lengths and
// principal point), where distortion-free cameras keep their pixels.
class EpipolarConstraint {
 public:
  EpipolarConstraint(const Camera& camera1, const Rigid3d& cam1_from_world, const Camera& camera2,
                     const Rigid3d& cam2_from_world);

  // Undistorted pixel of a keypoint of frame 1 or 2.
  Eigen::Vector2d Undistort1(const Eigen::Vector2d& pixel) const;
  Eigen::Vector2d Undistort2(const Eigen::Vector2d& pixel) const;

  // Squared error (pixels^2) of a pair of undistorted pixels: the Sampson
  // error, or, if the camera centres coincide (no epipolar geometry), the
  // squared transfer error of x1 under the rotation homography K2 R K1^-1.
  double SquaredError(const Eigen::Vector2d& undistorted1,
                      const Eigen::Vector2d& undistorted2) const;

  // F with x2^T F x1 = 0 for undistorted pixels; zero for coincident centres.
  const Eigen::Matrix3d& Fundamental() const { return fundamental_; }
  // K2 R K1^-1 (undistorted pixels, frame 1 -> 2).
  const Eigen::Matrix3d& RotationHomography() const { return homography_; }
  bool HasBaseline() const { return has_baseline_; }

 private:
  Camera camera1_;
  Camera camera2_;
  Eigen::Matrix3d calibration1_;
  Eigen::Matrix3d calibration2_;
  Eigen::Matrix3d fundamental_;
  Eigen::Matrix3d homography_;
  bool has_baseline_ = true;
};

// Matches the descriptors of two frames with known poses, allowing only
// pairs within max_epipolar_error of the epipolar constraint (ratio test and
// cross check among allowed pairs, as COLMAP's guided matcher). Blocked GEMM.
// @return matches in increasing point2D_idx1; throws on invalid options.
std::vector<FeatureMatch> MatchEpipolarGuided(const Camera& camera1, const Rigid3d& cam1_from_world,
                                              const std::vector<Eigen::Vector2d>& keypoints1,
                                              const FeatureDescriptors& descriptors1,
                                              const Camera& camera2, const Rigid3d& cam2_from_world,
                                              const std::vector<Eigen::Vector2d>& keypoints2,
                                              const FeatureDescriptors& descriptors2,
                                              const GuidedMatchingOptions& options);

// Two-view check: the matches whose error under EpipolarConstraint is at most
// max_error pixels, in their input order. Throws on out-of-range indices.
std::vector<FeatureMatch> FilterMatchesByEpipolarError(
    const Camera& camera1, const Rigid3d& cam1_from_world,
    const std::vector<Eigen::Vector2d>& keypoints1, const Camera& camera2,
    const Rigid3d& cam2_from_world, const std::vector<Eigen::Vector2d>& keypoints2,
    const std::vector<FeatureMatch>& matches, double max_error);

}  // namespace anchorloc
