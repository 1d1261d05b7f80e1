// A camera (intrinsics) as COLMAP 3.8 stores it.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "scene/camera_models.h"
#include "util/types.h"

namespace anchorloc {

// Intrinsics of one camera: model, image size in pixels and the model's
// parameters in COLMAP's order.
struct Camera {
  camera_t camera_id = kInvalidCameraId;
  CameraModelId model_id = CameraModelId::kSimplePinhole;
  uint64_t width = 0;   // pixels
  uint64_t height = 0;  // pixels
  std::vector<double> params;
  bool has_prior_focal_length = false;  // Only stored in database.db.

  // Pixel of a point in camera coordinates (z > 0 assumed).
  Eigen::Vector2d ImgFromCam(const Eigen::Vector3d& point_in_cam) const;

  // Normalized image-plane coordinates (x/z, y/z) of the ray through a pixel.
  Eigen::Vector2d CamFromImg(const Eigen::Vector2d& pixel) const;

  // Mean focal length in pixels.
  double MeanFocalLength() const;

  // True if the parameter count matches the model.
  bool HasValidParams() const;
};

}  // namespace anchorloc
