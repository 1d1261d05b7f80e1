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

  // A camera with COLMAP's default parameters for the model: the focal
  // length in pixels, the principal point at the image center, no distortion.
  static Camera Create(camera_t camera_id, CameraModelId model_id, double focal_length,
                       uint64_t width, uint64_t height);

  // Pixel of a point in camera coordinates (z > 0 assumed). Throws
  // anchorloc::Error if the model is unsupported or params has the wrong size.
  Eigen::Vector2d ImgFromCam(const Eigen::Vector3d& point_in_cam) const;

  // Normalized image-plane coordinates (x/z, y/z) of the ray through a pixel.
  // Throws like ImgFromCam.
  Eigen::Vector2d CamFromImg(const Eigen::Vector2d& pixel) const;

  // Unit-norm bearing vector (in camera coordinates, z > 0) through a pixel.
  Eigen::Vector3d CamRayFromImg(const Eigen::Vector2d& pixel) const;

  // A pixel threshold converted to normalized image-plane units (divided by
  // the mean focal length), as COLMAP's ImageToWorldThreshold.
  double CamFromImgThreshold(double pixels) const;

  // Mean focal length in pixels.
  double MeanFocalLength() const;

  // Focal lengths in pixels; for one-focal models both return f.
  double FocalLengthX() const;
  double FocalLengthY() const;

  // Principal point in pixels.
  double PrincipalPointX() const;
  double PrincipalPointY() const;

  // Parameter indices of the focal length(s), principal point and distortion.
  const std::vector<size_t>& FocalLengthIdxs() const;
  const std::vector<size_t>& PrincipalPointIdxs() const;
  const std::vector<size_t>& ExtraParamsIdxs() const;

  // True if the model is supported and the parameter count matches it.
  bool HasValidParams() const;

  // True, as COLMAP 3.8's Camera::HasBogusParams, if the principal point lies
  // outside the image, a focal length / max(width, height) is outside
  // [min_focal_length_ratio, max_focal_length_ratio], or a distortion
  // parameter exceeds max_extra_param in magnitude.
  bool HasBogusParams(double min_focal_length_ratio, double max_focal_length_ratio,
                      double max_extra_param) const;
};

}  // namespace anchorloc
