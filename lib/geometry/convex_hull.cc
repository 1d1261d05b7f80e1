#include "geometry/convex_hull.h"

#include <algorithm>

namespace anchorloc {
namespace {

// Twice the signed area of the triangle (o, a, b): > 0 if it turns left.
double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  // The lower chain left to right, then the upper one back; each point pops
  // the last while they do not turn left.
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  size_t size = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    while (size >= 2 && Cross(hull[size - 2], hull[size - 1], points[i]) <= 0.0) --size;
    hull[size++] = points[i];
  }
  const size_t lower_size = size + 1;
  for (size_t i = points.size() - 1; i-- > 0;) {
    while (size >= lower_size && Cross(hull[size - 2], hull[size - 1], points[i]) <= 0.0) --size;
    hull[size++] = points[i];
  }
  hull.resize(size - 1);  // the last point is the first
  return hull;
}

bool InConvexPolygon(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& point) {
  if (hull.size() < 3) return false;
  for (size_t i = 0; i < hull.size(); ++i) {
    if (Cross(hull[i], hull[(i + 1) % hull.size()], point) < 0.0) return false;
  }
  return true;
}

}  // namespace anchorloc
