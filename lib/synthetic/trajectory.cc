#include "synthetic/trajectory.h"

#include <Eigen/Geometry>

#include "util/error.h"

namespace anchorloc {

Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
               const Eigen::Vector3d& up) {
  const Eigen::Vector3d forward = target - eye;
  if (!(forward.norm() > 0.0)) ThrowError("LookAt: eye and target coincide");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d right = z.cross(up);
  if (!(right.norm() > 1e-9 * up.norm())) ThrowError("LookAt: view direction parallel to up");
  const Eigen::Vector3d x = right.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam_rotation;
  world_from_cam_rotation << x, y, z;
  const Eigen::Quaterniond cam_from_world_rotation(world_from_cam_rotation.transpose());
  return Rigid3d(cam_from_world_rotation.normalized(),
                 -(cam_from_world_rotation.normalized() * eye));
}

Rigid3d InterpolatePose(const Rigid3d& cam_from_world_a, const Rigid3d& cam_from_world_b,
                        double s) {
  const Eigen::Quaterniond rotation =
      cam_from_world_a.rotation.slerp(s, cam_from_world_b.rotation).normalized();
  const Eigen::Vector3d center =
      (1.0 - s) * ProjectionCenter(cam_from_world_a) + s * ProjectionCenter(cam_from_world_b);
  return Rigid3d(rotation, -(rotation * center));
}

std::vector<Rigid3d> ExposurePoses(const CameraTrajectory& trajectory, double t_mid,
                                   double exposure_s, int num_samples) {
  if (num_samples < 1) ThrowError("ExposurePoses: num_samples must be >= 1");
  if (exposure_s < 0.0) ThrowError("ExposurePoses: negative exposure");
  std::vector<Rigid3d> poses;
  if (num_samples == 1 || exposure_s == 0.0) {
    poses.push_back(trajectory(t_mid));
    return poses;
  }
  for (int k = 0; k < num_samples; ++k) {
    const double offset = ((k + 0.5) / num_samples - 0.5) * exposure_s;
    poses.push_back(trajectory(t_mid + offset));
  }
  return poses;
}

}  // namespace anchorloc
