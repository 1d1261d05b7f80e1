// Newton inversion of a camera model's distortion map, shared by the models
// in camera_models_perspective.h and camera_models_fisheye.h.
#pragma once

#include <cmath>
#include <cstddef>

namespace anchorloc {

// Iteration limits of IterativeUndistortion. COLMAP 3.8 stops once the
// squared step is below 1e-10 (steps ~1e-5, i.e. ~1e-2 px at f = 1000); we
// iterate until the step is below 1e-12 so that pixel round trips agree to
// well under 1e-9 px.
constexpr size_t kUndistortionMaxIterations = 100;
constexpr double kUndistortionMaxSquaredStep = 1e-24;
// Relative step of the central differences, with an absolute floor near 0.
constexpr double kUndistortionRelStep = 1e-6;
constexpr double kUndistortionMinStep = 1e-12;

// Solves (u, v) + Distortion(u, v) = (u0, v0) for (u, v) by Newton's method
// with a central-difference Jacobian, starting at (u0, v0) given in *u, *v.
// Model::Distortion(extra_params, u, v, &du, &dv) must be defined.
template <typename Model, typename T>
void IterativeUndistortion(const T* extra_params, T* u, T* v) {
  using std::abs;
  const T u0 = *u;
  const T v0 = *v;
  T x = u0;
  T y = v0;
  for (size_t iteration = 0; iteration < kUndistortionMaxIterations; ++iteration) {
    T step_x = abs(T(kUndistortionRelStep) * x);
    if (step_x < T(kUndistortionMinStep)) step_x = T(kUndistortionMinStep);
    T step_y = abs(T(kUndistortionRelStep) * y);
    if (step_y < T(kUndistortionMinStep)) step_y = T(kUndistortionMinStep);

    T dx, dy, dx_xb, dy_xb, dx_xf, dy_xf, dx_yb, dy_yb, dx_yf, dy_yf;
    Model::Distortion(extra_params, x, y, &dx, &dy);
    Model::Distortion(extra_params, x - step_x, y, &dx_xb, &dy_xb);
    Model::Distortion(extra_params, x + step_x, y, &dx_xf, &dy_xf);
    Model::Distortion(extra_params, x, y - step_y, &dx_yb, &dy_yb);
    Model::Distortion(extra_params, x, y + step_y, &dx_yf, &dy_yf);

    // Jacobian of (x, y) -> (x, y) + Distortion(x, y).
    const T j00 = T(1) + (dx_xf - dx_xb) / (T(2) * step_x);
    const T j01 = (dx_yf - dx_yb) / (T(2) * step_y);
    const T j10 = (dy_xf - dy_xb) / (T(2) * step_x);
    const T j11 = T(1) + (dy_yf - dy_yb) / (T(2) * step_y);
    const T residual_x = x + dx - u0;
    const T residual_y = y + dy - v0;
    const T det = j00 * j11 - j01 * j10;
    const T delta_x = (j11 * residual_x - j01 * residual_y) / det;
    const T delta_y = (j00 * residual_y - j10 * residual_x) / det;
    x -= delta_x;
    y -= delta_y;
    if (delta_x * delta_x + delta_y * delta_y < T(kUndistortionMaxSquaredStep)) {
      break;
    }
  }
  *u = x;
  *v = y;
}

}  // namespace anchorloc
