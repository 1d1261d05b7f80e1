#include "scene/image.h"

namespace anchorloc {

size_t Image::NumPoints3D() const {
  size_t num_points3D = 0;
  for (const Point2D& point2D : points2D) {
    if (point2D.HasPoint3D()) ++num_points3D;
  }
  return num_points3D;
}

}  // namespace anchorloc
