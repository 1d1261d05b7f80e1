// COLMAP 3.8 camera models: ids, names, parameter layouts. The templated
// projection (camera ray -> pixel) and unprojection (pixel -> normalized ray)
// of each model, and VisitCameraModel, live in scene/camera_models_impl.h.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace anchorloc {

// Model ids exactly as COLMAP 3.8 stores them in cameras.bin and database.db.
enum class CameraModelId : int {
  kSimplePinhole = 0,
  kPinhole = 1,
  kSimpleRadial = 2,
  kRadial = 3,
  kOpenCV = 4,
  kOpenCVFisheye = 5,
  kFullOpenCV = 6,
  kFOV = 7,
  kSimpleRadialFisheye = 8,
  kRadialFisheye = 9,
  kThinPrismFisheye = 10,
};

// True for the models this library projects and unprojects: ids 0-6, 8, 9
// (all of COLMAP 3.8's but FOV = 7 and THIN_PRISM_FISHEYE = 10).
bool IsSupportedCameraModel(int model_id);

// True for any id COLMAP 3.8 defines (0-10), supported or not.
bool IsKnownCameraModel(int model_id);

// Converts a raw id (from a file) to a model id; throws anchorloc::Error
// naming the id (and its name if known) if the model is unknown or
// unsupported.
CameraModelId CameraModelFromId(int model_id);

// Throws anchorloc::Error saying that model_id (and its name if known) is not
// supported.
[[noreturn]] void ThrowUnsupportedCameraModel(int model_id);

// "SIMPLE_RADIAL" <-> kSimpleRadial. The name lookup throws on unknown or
// unsupported names; CameraModelName also names FOV and THIN_PRISM_FISHEYE.
std::string CameraModelName(CameraModelId model_id);
CameraModelId CameraModelFromName(const std::string& name);

// Number of parameters of the model (e.g. 4 for SIMPLE_RADIAL: f, cx, cy, k),
// as COLMAP 3.8 defines it; also answers for FOV (5) and THIN_PRISM_FISHEYE
// (12) so readers can name the record. Throws for ids outside 0-10.
size_t CameraModelNumParams(CameraModelId model_id);

// Human-readable parameter list, e.g. "f, cx, cy, k".
std::string CameraModelParamsInfo(CameraModelId model_id);

// Parameter indices of the focal length(s): {0} for one-focal models
// (SIMPLE_*, RADIAL*), {0, 1} for two (PINHOLE, OPENCV*, FULL_OPENCV, ...).
const std::vector<size_t>& CameraModelFocalLengthIdxs(CameraModelId model_id);

// Parameter indices of the principal point (cx, cy).
const std::vector<size_t>& CameraModelPrincipalPointIdxs(CameraModelId model_id);

// Parameter indices of the distortion parameters (empty for pinholes).
const std::vector<size_t>& CameraModelExtraParamsIdxs(CameraModelId model_id);

// COLMAP's default parameters: the given focal length, the principal point at
// (width / 2, height / 2) pixels and zero distortion.
std::vector<double> CameraModelInitializeParams(CameraModelId model_id, double focal_length,
                                                size_t width, size_t height);

}  // namespace anchorloc
