// A registered image: pose, name, and its 2D keypoints' links to 3D points.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "util/types.h"

namespace anchorloc {

// One keypoint of an image as stored in images.bin/txt.
struct Point2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // pixels, COLMAP convention
  point3D_t point3D_id = kInvalidPoint3DId;
  bool HasPoint3D() const { return point3D_id != kInvalidPoint3DId; }
};

// An image of a reconstruction.
struct Image {
  image_t image_id = kInvalidImageId;
  std::string name;
  camera_t camera_id = kInvalidCameraId;
  Rigid3d cam_from_world;
  std::vector<Point2D> points2D;

  // Number of points2D with a 3D point.
  size_t NumPoints3D() const;
};

}  // namespace anchorloc
