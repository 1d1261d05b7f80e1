#include "geometry/epipolar.h"

#include <limits>

namespace anchorloc {

Eigen::Matrix3d EssentialMatrixFromRelativePose(const Rigid3d& cam2_from_cam1) {
  return CrossProductMatrix(cam2_from_cam1.translation) *
         cam2_from_cam1.rotation.toRotationMatrix();
}

Eigen::Matrix3d EssentialMatrixFromPoses(const Rigid3d& cam1_from_world,
                                         const Rigid3d& cam2_from_world) {
  return EssentialMatrixFromRelativePose(cam2_from_world * cam1_from_world.Inverse());
}

Eigen::Matrix3d FundamentalFromEssential(const Eigen::Matrix3d& essential,
                                         const Eigen::Matrix3d& calibration1,
                                         const Eigen::Matrix3d& calibration2) {
  return calibration2.transpose().inverse() * essential * calibration1.inverse();
}

double SampsonSquaredError(const Eigen::Matrix3d& fundamental, const Eigen::Vector2d& point1,
                           const Eigen::Vector2d& point2) {
  const Eigen::Vector3d line2 = fundamental * point1.homogeneous();
  const Eigen::Vector3d line1 = fundamental.transpose() * point2.homogeneous();
  const double residual = point2.homogeneous().dot(line2);
  const double denominator = line2.head<2>().squaredNorm() + line1.head<2>().squaredNorm();
  // Both gradients vanish for F = 0 (no constraint: error 0) or at the
  // epipoles of a degenerate F (a violated constraint has no finite error).
  if (denominator == 0.0) {
    return residual == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  }
  return residual * residual / denominator;
}

}  // namespace anchorloc
