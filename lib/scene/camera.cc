#include "scene/camera.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "scene/camera_models_impl.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Projection with the wrong number of parameters would read out of bounds.
void CheckParamsForProjection(const Camera& camera) {
  const CameraModelId model_id = CameraModelFromId(static_cast<int>(camera.model_id));
  const size_t expected = CameraModelNumParams(model_id);
  if (camera.params.size() != expected) {
    ThrowError("Camera ", camera.camera_id, " (", CameraModelName(model_id), ") has ",
               camera.params.size(), " parameters, expected ", expected);
  }
}

}  // namespace

Camera Camera::Create(camera_t camera_id, CameraModelId model_id, double focal_length,
                      uint64_t width, uint64_t height) {
  Camera camera;
  camera.camera_id = camera_id;
  camera.model_id = CameraModelFromId(static_cast<int>(model_id));
  camera.width = width;
  camera.height = height;
  camera.params = CameraModelInitializeParams(model_id, focal_length, width, height);
  return camera;
}

Eigen::Vector2d Camera::ImgFromCam(const Eigen::Vector3d& point_in_cam) const {
  CheckParamsForProjection(*this);
  Eigen::Vector2d pixel;
  VisitCameraModel(model_id, [&](auto model) {
    decltype(model)::ImgFromCam(params.data(), point_in_cam.x(), point_in_cam.y(), point_in_cam.z(),
                                &pixel.x(), &pixel.y());
  });
  return pixel;
}

Eigen::Vector2d Camera::CamFromImg(const Eigen::Vector2d& pixel) const {
  CheckParamsForProjection(*this);
  Eigen::Vector2d normalized;
  VisitCameraModel(model_id, [&](auto model) {
    decltype(model)::CamFromImg(params.data(), pixel.x(), pixel.y(), &normalized.x(),
                                &normalized.y());
  });
  return normalized;
}

Eigen::Vector3d Camera::CamRayFromImg(const Eigen::Vector2d& pixel) const {
  return CamFromImg(pixel).homogeneous().normalized();
}

double Camera::CamFromImgThreshold(double pixels) const { return pixels / MeanFocalLength(); }

double Camera::MeanFocalLength() const {
  const std::vector<size_t>& idxs = FocalLengthIdxs();
  double sum = 0.0;
  for (const size_t idx : idxs) sum += params.at(idx);
  return sum / idxs.size();
}

double Camera::FocalLengthX() const { return params.at(FocalLengthIdxs()[0]); }

double Camera::FocalLengthY() const { return params.at(FocalLengthIdxs().back()); }

double Camera::PrincipalPointX() const { return params.at(PrincipalPointIdxs()[0]); }

double Camera::PrincipalPointY() const { return params.at(PrincipalPointIdxs()[1]); }

const std::vector<size_t>& Camera::FocalLengthIdxs() const {
  return CameraModelFocalLengthIdxs(model_id);
}

const std::vector<size_t>& Camera::PrincipalPointIdxs() const {
  return CameraModelPrincipalPointIdxs(model_id);
}

const std::vector<size_t>& Camera::ExtraParamsIdxs() const {
  return CameraModelExtraParamsIdxs(model_id);
}

bool Camera::HasValidParams() const {
  const int id = static_cast<int>(model_id);
  return IsSupportedCameraModel(id) && params.size() == CameraModelNumParams(model_id);
}

bool Camera::HasBogusParams(double min_focal_length_ratio, double max_focal_length_ratio,
                            double max_extra_param) const {
  const double cx = PrincipalPointX();
  const double cy = PrincipalPointY();
  if (cx < 0 || cx > width || cy < 0 || cy > height) return true;
  const double max_size = static_cast<double>(std::max(width, height));
  for (const size_t idx : FocalLengthIdxs()) {
    const double ratio = params.at(idx) / max_size;
    if (ratio < min_focal_length_ratio || ratio > max_focal_length_ratio) {
      return true;
    }
  }
  for (const size_t idx : ExtraParamsIdxs()) {
    if (std::abs(params.at(idx)) > max_extra_param) return true;
  }
  return false;
}

}  // namespace anchorloc
