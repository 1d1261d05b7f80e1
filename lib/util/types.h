// Identifier types and invalid-id constants, with COLMAP 3.8's widths and values.
#pragma once

#include <cstdint>
#include <limits>

namespace anchorloc {

using camera_t = uint32_t;
using image_t = uint32_t;
using image_pair_t = uint64_t;
using point2D_t = uint32_t;
using point3D_t = uint64_t;

constexpr camera_t kInvalidCameraId = std::numeric_limits<camera_t>::max();
constexpr image_t kInvalidImageId = std::numeric_limits<image_t>::max();
constexpr image_pair_t kInvalidImagePairId = std::numeric_limits<image_pair_t>::max();
constexpr point2D_t kInvalidPoint2DIdx = std::numeric_limits<point2D_t>::max();
constexpr point3D_t kInvalidPoint3DId = std::numeric_limits<point3D_t>::max();

}  // namespace anchorloc
