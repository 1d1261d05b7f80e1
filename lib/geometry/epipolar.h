// Epipolar geometry between two views with known poses: essential and
// fundamental matrices and the Sampson error (Hartley & Zisserman, "Multiple
// View Geometry in Computer Vision", 2nd ed., sections 9.2, 9.6 and 11.4.3).
#pragma once

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace anchorloc {

// The skew-symmetric matrix [v]_x with [v]_x * w = v.cross(w).
inline Eigen::Matrix3d CrossProductMatrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d matrix;
  matrix << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),        //
      -v.y(), v.x(), 0.0;
  return matrix;
}

// E = [t]_x R for cam2_from_cam1 = (R, t), so that x2^T E x1 = 0 for the
// normalized image points (x/z, y/z, 1) of one 3D point (H&Z eq. 9.12).
Eigen::Matrix3d EssentialMatrixFromRelativePose(const Rigid3d& cam2_from_cam1);

// The essential matrix between two absolute poses, image 1 -> image 2.
Eigen::Matrix3d EssentialMatrixFromPoses(const Rigid3d& cam1_from_world,
                                         const Rigid3d& cam2_from_world);

// F = K2^-T E K1^-1 with the calibration matrices K1, K2 (H&Z eq. 9.13).
// @param essential  the essential matrix mapping image 1 to image 2.
// @param calibration1, calibration2  invertible upper-triangular K matrices.
// @return the fundamental matrix with x2^T F x1 = 0 for pixels x1, x2.
Eigen::Matrix3d FundamentalFromEssential(const Eigen::Matrix3d& essential,
                                         const Eigen::Matrix3d& calibration1,
                                         const Eigen::Matrix3d& calibration2);

// Squared Sampson error (x2^T F x1)^2 / (|(F x1)_12|^2 + |(F^T x2)_12|^2),
// the first-order approximation of the squared geometric error (H&Z eq. 11.9),
// in squared units of the point coordinates (0 for F = 0).
double SampsonSquaredError(const Eigen::Matrix3d& fundamental, const Eigen::Vector2d& point1,
                           const Eigen::Vector2d& point2);

}  // namespace anchorloc
