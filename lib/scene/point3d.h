// A 3D point with its track (the observations that see it).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "util/types.h"

namespace anchorloc {

// One observation of a 3D point: image and keypoint index.
struct TrackElement {
  image_t image_id = kInvalidImageId;
  point2D_t point2D_idx = kInvalidPoint2DIdx;
  bool operator==(const TrackElement& other) const {
    return image_id == other.image_id && point2D_idx == other.point2D_idx;
  }
};

// A triangulated scene point.
struct Point3D {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Matrix<uint8_t, 3, 1> color = Eigen::Matrix<uint8_t, 3, 1>::Zero();
  double error = -1.0;  // mean reprojection error in pixels; -1 if unknown
  std::vector<TrackElement> track;
};

}  // namespace anchorloc
