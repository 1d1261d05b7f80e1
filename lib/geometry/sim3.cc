#include "geometry/sim3.h"

namespace anchorloc {

Eigen::Matrix<double, 3, 4> Sim3d::ToMatrix() const {
  Eigen::Matrix<double, 3, 4> matrix;
  matrix.leftCols<3>() = scale * rotation.toRotationMatrix();
  matrix.col(3) = translation;
  return matrix;
}

Sim3d Sim3d::Inverse() const {
  const double inverse_scale = 1.0 / scale;
  const Eigen::Quaterniond inverse_rotation = rotation.inverse();
  return Sim3d(inverse_scale, inverse_rotation, inverse_scale * (inverse_rotation * -translation));
}

Sim3d operator*(const Sim3d& c_from_b, const Sim3d& b_from_a) {
  return Sim3d(c_from_b.scale * b_from_a.scale,
               (c_from_b.rotation * b_from_a.rotation).normalized(),
               c_from_b.scale * (c_from_b.rotation * b_from_a.translation) + c_from_b.translation);
}

Rigid3d TransformCamFromWorld(const Sim3d& new_from_old_world, const Rigid3d& cam_from_old_world) {
  // cam_from_old = (R_c, t_c), old_from_new = (1/s, R^T, -R^T t / s). Scaling
  // the camera frame by s makes s * cam_from_old * old_from_new rigid:
  // rotation R_c R^T, translation s t_c - R_c R^T t.
  const Eigen::Quaterniond rotation =
      (cam_from_old_world.rotation * new_from_old_world.rotation.inverse()).normalized();
  return Rigid3d(rotation, new_from_old_world.scale * cam_from_old_world.translation -
                               rotation * new_from_old_world.translation);
}

}  // namespace anchorloc
