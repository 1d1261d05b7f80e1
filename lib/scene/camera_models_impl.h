// All templated camera models and a dispatcher from a runtime model id to the
// model's type. Include this header to project with a model; the model
// concept is documented in camera_models_perspective.h.
#pragma once

#include <utility>

#include "scene/camera_models.h"
#include "scene/camera_models_fisheye.h"
#include "scene/camera_models_perspective.h"

namespace anchorloc {

// Calls f(Model{}) for the model struct of model_id and returns its result;
// e.g. VisitCameraModel(id, [&](auto model) {
//   using Model = decltype(model);
//   Model::ImgFromCam(params, u, v, w, &x, &y); });
// Throws anchorloc::Error for ids without a templated model (FOV,
// THIN_PRISM_FISHEYE, out-of-range values). All branches of f must return the
// same type.
template <typename F>
decltype(auto) VisitCameraModel(CameraModelId model_id, F&& f) {
  switch (model_id) {
    case CameraModelId::kSimplePinhole: return std::forward<F>(f)(SimplePinholeCameraModel{});
    case CameraModelId::kPinhole: return std::forward<F>(f)(PinholeCameraModel{});
    case CameraModelId::kSimpleRadial: return std::forward<F>(f)(SimpleRadialCameraModel{});
    case CameraModelId::kRadial: return std::forward<F>(f)(RadialCameraModel{});
    case CameraModelId::kOpenCV: return std::forward<F>(f)(OpenCVCameraModel{});
    case CameraModelId::kOpenCVFisheye: return std::forward<F>(f)(OpenCVFisheyeCameraModel{});
    case CameraModelId::kFullOpenCV: return std::forward<F>(f)(FullOpenCVCameraModel{});
    case CameraModelId::kSimpleRadialFisheye:
      return std::forward<F>(f)(SimpleRadialFisheyeCameraModel{});
    case CameraModelId::kRadialFisheye: return std::forward<F>(f)(RadialFisheyeCameraModel{});
    default: break;
  }
  ThrowUnsupportedCameraModel(static_cast<int>(model_id));
}

}  // namespace anchorloc
