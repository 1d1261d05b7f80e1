// Camera poses for synthetic sequences: look-at poses, interpolation and the
// poses sampled over a frame's exposure (for motion blur).
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace anchorloc {

// A continuous camera path: cam_from_world at time t (seconds).
using CameraTrajectory = std::function<Rigid3d(double t)>;

// cam_from_world of a camera at `eye` looking at `target`, with image y (down)
// pointing away from `up` (COLMAP camera frame: x right, y down, z forward).
// Throws anchorloc::Error if eye == target or the view is parallel to up.
Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
               const Eigen::Vector3d& up);

// Pose between a (s = 0) and b (s = 1): rotations slerped, camera centres
// interpolated linearly.
Rigid3d InterpolatePose(const Rigid3d& cam_from_world_a, const Rigid3d& cam_from_world_b, double s);

// `num_samples` poses evenly spread over [t_mid - exposure/2, t_mid +
// exposure/2] (sample centres), to average into one motion-blurred frame.
// One sample (or zero exposure) gives the single pose at t_mid.
std::vector<Rigid3d> ExposurePoses(const CameraTrajectory& trajectory, double t_mid,
                                   double exposure_s, int num_samples);

}  // namespace anchorloc
