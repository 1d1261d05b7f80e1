// Convex hulls of point sets in the plane.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace anchorloc {

// The convex hull of `points`, counter-clockwise from the lowest-x (then
// lowest-y) point, collinear points on its edges left out (Andrew's monotone
// chain: A. M. Andrew, "Another efficient algorithm for convex hulls in two
// dimensions", Inf. Process. Lett. 9(5), 1979). Fewer than 3 distinct,
// non-collinear points give their distinct extremes (0, 1 or 2 points).
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> points);

// True if `point` lies in the counter-clockwise convex polygon `hull` (its
// edges included); false for a hull of fewer than 3 vertices.
bool InConvexPolygon(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& point);

}  // namespace anchorloc
