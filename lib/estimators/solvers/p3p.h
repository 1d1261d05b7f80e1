// Minimal absolute pose from three bearing-vector / 3D-point pairs.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"

namespace anchorloc {

// Lambda Twist P3P: Persson & Nordberg, "Lambda Twist: An Accurate Fast
// Robust Perspective Three Point (P3P) Solver", ECCV 2018.
//
// Finds every cam_from_world with bearings[i] parallel to, and pointing the
// same way as, cam_from_world * points3D[i] (positive depth). Bearings need
// not be unit length (they are normalized). Clears *cam_from_world and writes
// up to 4 poses; returns their number (0 for degenerate input, e.g. collinear
// points or parallel bearings).
int P3P(const std::array<Eigen::Vector3d, 3>& bearings,
        const std::array<Eigen::Vector3d, 3>& points3D, std::vector<Rigid3d>* cam_from_world);

// Real root of t^3 + b t^2 + c t + d = 0 (the largest if there are three),
// polished by Newton's method. Exposed for testing.
double SolveCubicOneRealRoot(double b, double c, double d);

}  // namespace anchorloc
