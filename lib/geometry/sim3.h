// Similarity transform target_from_source = (scale, rotation, translation):
// x_t = s R x_s + t.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/rigid3.h"

namespace anchorloc {

// A 3D similarity stored as a positive scale, a unit quaternion and a
// translation. Named by what it maps, e.g. `new_from_old_world`.
struct Sim3d {
  double scale = 1.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Sim3d() = default;
  Sim3d(double scale, const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : scale(scale), rotation(rotation), translation(translation) {}

  // The similarity with unit scale equal to a rigid transform.
  explicit Sim3d(const Rigid3d& rigid)
      : scale(1.0), rotation(rigid.rotation), translation(rigid.translation) {}

  // The 3x4 matrix [s R | t].
  Eigen::Matrix<double, 3, 4> ToMatrix() const;

  // Maps a point from the source to the target frame.
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return scale * (rotation * point) + translation;
  }

  // The inverse similarity source_from_target.
  Sim3d Inverse() const;
};

// c_from_a = c_from_b * b_from_a.
Sim3d operator*(const Sim3d& c_from_b, const Sim3d& b_from_a);

// The pose of a camera after its world frame is mapped by new_from_old_world:
// new cam_from_world such that cam_from_new_world * (new_from_old_world * X)
// equals scale * (cam_from_old_world * X) (camera centre moves with the world,
// orientation is kept, camera coordinates scale by new_from_old_world.scale).
Rigid3d TransformCamFromWorld(const Sim3d& new_from_old_world, const Rigid3d& cam_from_old_world);

}  // namespace anchorloc
