#include "scene/camera_models.h"

#include <array>

#include "scene/camera_models_impl.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Everything COLMAP 3.8 says about one model id, whether or not we project
// with it.
struct ModelInfo {
  int id;
  const char* name;
  size_t num_params;
  const char* params_info;
  std::vector<size_t> focal_length_idxs;
  std::vector<size_t> principal_point_idxs;
  std::vector<size_t> extra_params_idxs;
  bool supported;
};

template <typename Model>
ModelInfo InfoFromModel() {
  return {static_cast<int>(Model::kModelId),
          Model::kName,
          Model::kNumParams,
          Model::kParamsInfo,
          {Model::kFocalLengthIdxs.begin(), Model::kFocalLengthIdxs.end()},
          {Model::kPrincipalPointIdxs.begin(), Model::kPrincipalPointIdxs.end()},
          {Model::kExtraParamsIdxs.begin(), Model::kExtraParamsIdxs.end()},
          true};
}

constexpr int kNumKnownModels = 11;

// Indexed by model id. FOV and THIN_PRISM_FISHEYE are described from COLMAP
// 3.8's src/base/camera_models.h so that error messages can name them.
const std::array<ModelInfo, kNumKnownModels>& ModelInfos() {
  static const std::array<ModelInfo, kNumKnownModels> infos = {
      InfoFromModel<SimplePinholeCameraModel>(),
      InfoFromModel<PinholeCameraModel>(),
      InfoFromModel<SimpleRadialCameraModel>(),
      InfoFromModel<RadialCameraModel>(),
      InfoFromModel<OpenCVCameraModel>(),
      InfoFromModel<OpenCVFisheyeCameraModel>(),
      InfoFromModel<FullOpenCVCameraModel>(),
      ModelInfo{7, "FOV", 5, "fx, fy, cx, cy, omega", {0, 1}, {2, 3}, {4}, false},
      InfoFromModel<SimpleRadialFisheyeCameraModel>(),
      InfoFromModel<RadialFisheyeCameraModel>(),
      ModelInfo{10,
                "THIN_PRISM_FISHEYE",
                12,
                "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1",
                {0, 1},
                {2, 3},
                {4, 5, 6, 7, 8, 9, 10, 11},
                false}};
  return infos;
}

// Info of a known id; throws for ids outside 0-10.
const ModelInfo& KnownInfo(CameraModelId model_id) {
  const int id = static_cast<int>(model_id);
  if (!IsKnownCameraModel(id)) {
    ThrowError("Camera model id ", id, " is unknown (COLMAP 3.8 defines ids 0-10)");
  }
  const ModelInfo& info = ModelInfos()[id];
  return info;
}

}  // namespace

bool IsKnownCameraModel(int model_id) { return model_id >= 0 && model_id < kNumKnownModels; }

bool IsSupportedCameraModel(int model_id) {
  return IsKnownCameraModel(model_id) && ModelInfos()[model_id].supported;
}

void ThrowUnsupportedCameraModel(int model_id) {
  if (IsKnownCameraModel(model_id)) {
    ThrowError("Camera model id ", model_id, " (", ModelInfos()[model_id].name,
               ") is not supported; supported models: SIMPLE_PINHOLE, "
               "PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, OPENCV_FISHEYE, "
               "FULL_OPENCV, SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE");
  }
  ThrowError("Camera model id ", model_id,
             " is unknown and not supported (COLMAP 3.8 defines ids 0-10)");
}

CameraModelId CameraModelFromId(int model_id) {
  if (!IsSupportedCameraModel(model_id)) {
    ThrowUnsupportedCameraModel(model_id);
  }
  return static_cast<CameraModelId>(model_id);
}

std::string CameraModelName(CameraModelId model_id) { return KnownInfo(model_id).name; }

CameraModelId CameraModelFromName(const std::string& name) {
  for (const ModelInfo& info : ModelInfos()) {
    if (name == info.name) return CameraModelFromId(info.id);
  }
  ThrowError("Camera model name \"", name, "\" is unknown");
}

size_t CameraModelNumParams(CameraModelId model_id) { return KnownInfo(model_id).num_params; }

std::string CameraModelParamsInfo(CameraModelId model_id) {
  return KnownInfo(model_id).params_info;
}

const std::vector<size_t>& CameraModelFocalLengthIdxs(CameraModelId model_id) {
  return KnownInfo(model_id).focal_length_idxs;
}

const std::vector<size_t>& CameraModelPrincipalPointIdxs(CameraModelId model_id) {
  return KnownInfo(model_id).principal_point_idxs;
}

const std::vector<size_t>& CameraModelExtraParamsIdxs(CameraModelId model_id) {
  return KnownInfo(model_id).extra_params_idxs;
}

std::vector<double> CameraModelInitializeParams(CameraModelId model_id, double focal_length,
                                                size_t width, size_t height) {
  const ModelInfo& info = KnownInfo(model_id);
  std::vector<double> params(info.num_params, 0.0);
  for (const size_t idx : info.focal_length_idxs) params[idx] = focal_length;
  params[info.principal_point_idxs[0]] = width / 2.0;
  params[info.principal_point_idxs[1]] = height / 2.0;
  // FOV's omega defaults to 1e-2 in COLMAP 3.8; all other extras to 0.
  if (model_id == CameraModelId::kFOV) params[4] = 1e-2;
  return params;
}

}  // namespace anchorloc
