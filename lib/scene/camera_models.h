// COLMAP 3.8 camera models: ids, names, parameter layouts, and templated
// projection (camera ray -> pixel) and unprojection (pixel -> normalized ray).
#pragma once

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

// True for the models this library projects and unprojects.
bool IsSupportedCameraModel(int model_id);

// Converts a raw id (from a file) to a model id; throws anchorloc::Error
// naming the id if the model is unknown or unsupported.
CameraModelId CameraModelFromId(int model_id);

// "SIMPLE_RADIAL" <-> kSimpleRadial; the name lookup throws on unknown names.
std::string CameraModelName(CameraModelId model_id);
CameraModelId CameraModelFromName(const std::string& name);

// Number of parameters of the model (e.g. 4 for SIMPLE_RADIAL: f, cx, cy, k).
size_t CameraModelNumParams(CameraModelId model_id);

// Human-readable parameter list, e.g. "f, cx, cy, k".
std::string CameraModelParamsInfo(CameraModelId model_id);

}  // namespace anchorloc
