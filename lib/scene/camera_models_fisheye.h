// Templated COLMAP 3.8 fisheye camera models: equidistant projection
// theta = atan(r) of the normalized radius r, then a polynomial in theta.
// The model concept is documented in camera_models_perspective.h.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "scene/camera_model_undistortion.h"
#include "scene/camera_models_perspective.h"

namespace anchorloc {

// Distortion of the equidistant fisheye models: (u, v) is scaled from radius
// r to theta_d = theta * (1 + c[0] theta^2 + c[1] theta^4 + ...), theta =
// atan(r), with num_coeffs coefficients c. Below machine epsilon the map is
// the identity, as in COLMAP 3.8.
template <size_t num_coeffs, typename T>
void FisheyeDistortion(const T* coeffs, T u, T v, T* du, T* dv) {
  using std::atan;
  using std::sqrt;
  const T r = sqrt(u * u + v * v);
  if (r > T(std::numeric_limits<double>::epsilon())) {
    const T theta = atan(r);
    const T theta2 = theta * theta;
    T power = theta2;
    T polynomial = T(1);
    for (size_t i = 0; i < num_coeffs; ++i) {
      polynomial += coeffs[i] * power;
      power *= theta2;
    }
    const T scale = theta * polynomial / r;
    *du = u * scale - u;
    *dv = v * scale - v;
  } else {
    *du = T(0);
    *dv = T(0);
  }
}

// OPENCV_FISHEYE (id 5): fx, fy, cx, cy, k1, k2, k3, k4;
// theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8).
struct OpenCVFisheyeCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kOpenCVFisheye;
  static constexpr size_t kNumParams = 8;
  static constexpr const char* kName = "OPENCV_FISHEYE";
  static constexpr const char* kParamsInfo = "fx, fy, cx, cy, k1, k2, k3, k4";
  static constexpr std::array<size_t, 2> kFocalLengthIdxs = {0, 1};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {2, 3};
  static constexpr std::array<size_t, 4> kExtraParamsIdxs = {4, 5, 6, 7};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    DistortAndScaleTwoFocal<OpenCVFisheyeCameraModel>(params, u / w, v / w, x, y);
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[2]) / params[0];
    *v = (y - params[3]) / params[1];
    IterativeUndistortion<OpenCVFisheyeCameraModel>(&params[4], u, v);
  }
  template <typename T>
  static void Distortion(const T* extra, T u, T v, T* du, T* dv) {
    FisheyeDistortion<4>(extra, u, v, du, dv);
  }
};

// SIMPLE_RADIAL_FISHEYE (id 8): f, cx, cy, k; theta_d = theta (1 + k theta^2).
struct SimpleRadialFisheyeCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kSimpleRadialFisheye;
  static constexpr size_t kNumParams = 4;
  static constexpr const char* kName = "SIMPLE_RADIAL_FISHEYE";
  static constexpr const char* kParamsInfo = "f, cx, cy, k";
  static constexpr std::array<size_t, 1> kFocalLengthIdxs = {0};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {1, 2};
  static constexpr std::array<size_t, 1> kExtraParamsIdxs = {3};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    DistortAndScaleOneFocal<SimpleRadialFisheyeCameraModel>(params, u / w, v / w, x, y);
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[1]) / params[0];
    *v = (y - params[2]) / params[0];
    IterativeUndistortion<SimpleRadialFisheyeCameraModel>(&params[3], u, v);
  }
  template <typename T>
  static void Distortion(const T* extra, T u, T v, T* du, T* dv) {
    FisheyeDistortion<1>(extra, u, v, du, dv);
  }
};

// RADIAL_FISHEYE (id 9): f, cx, cy, k1, k2;
// theta_d = theta (1 + k1 theta^2 + k2 theta^4).
struct RadialFisheyeCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kRadialFisheye;
  static constexpr size_t kNumParams = 5;
  static constexpr const char* kName = "RADIAL_FISHEYE";
  static constexpr const char* kParamsInfo = "f, cx, cy, k1, k2";
  static constexpr std::array<size_t, 1> kFocalLengthIdxs = {0};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {1, 2};
  static constexpr std::array<size_t, 2> kExtraParamsIdxs = {3, 4};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    DistortAndScaleOneFocal<RadialFisheyeCameraModel>(params, u / w, v / w, x, y);
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[1]) / params[0];
    *v = (y - params[2]) / params[0];
    IterativeUndistortion<RadialFisheyeCameraModel>(&params[3], u, v);
  }
  template <typename T>
  static void Distortion(const T* extra, T u, T v, T* du, T* dv) {
    FisheyeDistortion<2>(extra, u, v, du, dv);
  }
};

}  // namespace anchorloc
