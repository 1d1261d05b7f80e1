// Templated COLMAP 3.8 perspective camera models (no fisheye mapping): the
// pinhole models, the polynomial radial models and the OpenCV models.
//
// Concept shared with camera_models_fisheye.h. Each model is a stateless
// struct with kModelId, kNumParams, kName, kParamsInfo, kFocalLengthIdxs,
// kPrincipalPointIdxs, kExtraParamsIdxs and, for any T with basic arithmetic
// (double or ceres::Jet; math functions are called unqualified so that ADL
// finds ceres' overloads):
//   ImgFromCam(params, u, v, w, &x, &y): pixel (x, y) of camera point (u, v, w);
//   CamFromImg(params, x, y, &u, &v): normalized coordinates (u/w, v/w) of the
//     ray through pixel (x, y), by iterative undistortion where needed;
//   Distortion(extra_params, u, v, &du, &dv): distorted minus undistorted
//     normalized coordinates (models with distortion only).
// Parameters follow COLMAP 3.8's order exactly (src/base/camera_models.h).
#pragma once

#include <array>
#include <cstddef>

#include "scene/camera_model_undistortion.h"
#include "scene/camera_models.h"

namespace anchorloc {

// Pixel from normalized coordinates with one focal length: f * p + c.
template <typename Model, typename T>
void DistortAndScaleOneFocal(const T* params, T u, T v, T* x, T* y) {
  T du, dv;
  Model::Distortion(&params[3], u, v, &du, &dv);
  *x = params[0] * (u + du) + params[1];
  *y = params[0] * (v + dv) + params[2];
}

// Pixel from normalized coordinates with two focal lengths.
template <typename Model, typename T>
void DistortAndScaleTwoFocal(const T* params, T u, T v, T* x, T* y) {
  T du, dv;
  Model::Distortion(&params[4], u, v, &du, &dv);
  *x = params[0] * (u + du) + params[2];
  *y = params[1] * (v + dv) + params[3];
}

// SIMPLE_PINHOLE (id 0): f, cx, cy.
struct SimplePinholeCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kSimplePinhole;
  static constexpr size_t kNumParams = 3;
  static constexpr const char* kName = "SIMPLE_PINHOLE";
  static constexpr const char* kParamsInfo = "f, cx, cy";
  static constexpr std::array<size_t, 1> kFocalLengthIdxs = {0};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {1, 2};
  static constexpr std::array<size_t, 0> kExtraParamsIdxs = {};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    *x = params[0] * (u / w) + params[1];
    *y = params[0] * (v / w) + params[2];
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[1]) / params[0];
    *v = (y - params[2]) / params[0];
  }
};

// PINHOLE (id 1): fx, fy, cx, cy.
struct PinholeCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kPinhole;
  static constexpr size_t kNumParams = 4;
  static constexpr const char* kName = "PINHOLE";
  static constexpr const char* kParamsInfo = "fx, fy, cx, cy";
  static constexpr std::array<size_t, 2> kFocalLengthIdxs = {0, 1};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {2, 3};
  static constexpr std::array<size_t, 0> kExtraParamsIdxs = {};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    *x = params[0] * (u / w) + params[2];
    *y = params[1] * (v / w) + params[3];
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[2]) / params[0];
    *v = (y - params[3]) / params[1];
  }
};

// SIMPLE_RADIAL (id 2): f, cx, cy, k; radial factor 1 + k r^2.
struct SimpleRadialCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kSimpleRadial;
  static constexpr size_t kNumParams = 4;
  static constexpr const char* kName = "SIMPLE_RADIAL";
  static constexpr const char* kParamsInfo = "f, cx, cy, k";
  static constexpr std::array<size_t, 1> kFocalLengthIdxs = {0};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {1, 2};
  static constexpr std::array<size_t, 1> kExtraParamsIdxs = {3};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    DistortAndScaleOneFocal<SimpleRadialCameraModel>(params, u / w, v / w, x, y);
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[1]) / params[0];
    *v = (y - params[2]) / params[0];
    IterativeUndistortion<SimpleRadialCameraModel>(&params[3], u, v);
  }
  template <typename T>
  static void Distortion(const T* extra, T u, T v, T* du, T* dv) {
    const T radial = extra[0] * (u * u + v * v);
    *du = u * radial;
    *dv = v * radial;
  }
};

// RADIAL (id 3): f, cx, cy, k1, k2; radial factor 1 + k1 r^2 + k2 r^4.
struct RadialCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kRadial;
  static constexpr size_t kNumParams = 5;
  static constexpr const char* kName = "RADIAL";
  static constexpr const char* kParamsInfo = "f, cx, cy, k1, k2";
  static constexpr std::array<size_t, 1> kFocalLengthIdxs = {0};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {1, 2};
  static constexpr std::array<size_t, 2> kExtraParamsIdxs = {3, 4};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    DistortAndScaleOneFocal<RadialCameraModel>(params, u / w, v / w, x, y);
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[1]) / params[0];
    *v = (y - params[2]) / params[0];
    IterativeUndistortion<RadialCameraModel>(&params[3], u, v);
  }
  template <typename T>
  static void Distortion(const T* extra, T u, T v, T* du, T* dv) {
    const T r2 = u * u + v * v;
    const T radial = extra[0] * r2 + extra[1] * r2 * r2;
    *du = u * radial;
    *dv = v * radial;
  }
};

// OPENCV (id 4): fx, fy, cx, cy, k1, k2, p1, p2 (Brown-Conrady, 2 radial and
// 2 tangential terms).
struct OpenCVCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kOpenCV;
  static constexpr size_t kNumParams = 8;
  static constexpr const char* kName = "OPENCV";
  static constexpr const char* kParamsInfo = "fx, fy, cx, cy, k1, k2, p1, p2";
  static constexpr std::array<size_t, 2> kFocalLengthIdxs = {0, 1};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {2, 3};
  static constexpr std::array<size_t, 4> kExtraParamsIdxs = {4, 5, 6, 7};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    DistortAndScaleTwoFocal<OpenCVCameraModel>(params, u / w, v / w, x, y);
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[2]) / params[0];
    *v = (y - params[3]) / params[1];
    IterativeUndistortion<OpenCVCameraModel>(&params[4], u, v);
  }
  template <typename T>
  static void Distortion(const T* extra, T u, T v, T* du, T* dv) {
    const T k1 = extra[0], k2 = extra[1], p1 = extra[2], p2 = extra[3];
    const T uu = u * u, uv = u * v, vv = v * v;
    const T r2 = uu + vv;
    const T radial = k1 * r2 + k2 * r2 * r2;
    *du = u * radial + T(2) * p1 * uv + p2 * (r2 + T(2) * uu);
    *dv = v * radial + T(2) * p2 * uv + p1 * (r2 + T(2) * vv);
  }
};

// FULL_OPENCV (id 6): fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6; rational
// radial factor (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6).
struct FullOpenCVCameraModel {
  static constexpr CameraModelId kModelId = CameraModelId::kFullOpenCV;
  static constexpr size_t kNumParams = 12;
  static constexpr const char* kName = "FULL_OPENCV";
  static constexpr const char* kParamsInfo = "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6";
  static constexpr std::array<size_t, 2> kFocalLengthIdxs = {0, 1};
  static constexpr std::array<size_t, 2> kPrincipalPointIdxs = {2, 3};
  static constexpr std::array<size_t, 8> kExtraParamsIdxs = {4, 5, 6, 7, 8, 9, 10, 11};

  template <typename T>
  static void ImgFromCam(const T* params, T u, T v, T w, T* x, T* y) {
    DistortAndScaleTwoFocal<FullOpenCVCameraModel>(params, u / w, v / w, x, y);
  }
  template <typename T>
  static void CamFromImg(const T* params, T x, T y, T* u, T* v) {
    *u = (x - params[2]) / params[0];
    *v = (y - params[3]) / params[1];
    IterativeUndistortion<FullOpenCVCameraModel>(&params[4], u, v);
  }
  template <typename T>
  static void Distortion(const T* extra, T u, T v, T* du, T* dv) {
    const T k1 = extra[0], k2 = extra[1], p1 = extra[2], p2 = extra[3];
    const T k3 = extra[4], k4 = extra[5], k5 = extra[6], k6 = extra[7];
    const T uu = u * u, uv = u * v, vv = v * v;
    const T r2 = uu + vv;
    const T r4 = r2 * r2;
    const T r6 = r4 * r2;
    const T radial = (T(1) + k1 * r2 + k2 * r4 + k3 * r6) / (T(1) + k4 * r2 + k5 * r4 + k6 * r6);
    *du = u * radial + T(2) * p1 * uv + p2 * (r2 + T(2) * uu) - u;
    *dv = v * radial + T(2) * p2 * uv + p1 * (r2 + T(2) * vv) - v;
  }
};

}  // namespace anchorloc
