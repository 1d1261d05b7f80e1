// Ray-casting renderer: one camera (COLMAP model and pixel convention) looking
// at a SyntheticScene, lit by a point light at the camera centre.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "image/bitmap.h"
#include "scene/camera.h"
#include "synthetic/synthetic_scene.h"

namespace anchorloc {

// How a frame is exposed and recorded.
struct RenderOptions {
  // Rays per pixel side (n x n samples on a regular grid inside each pixel).
  int supersampling = 2;
  // Light at the camera: a frontal white surface at light_reference_distance_mm
  // receives irradiance light_power; it falls off as 1/d^2 and as the cosine
  // of the incidence angle.
  double light_power = 1.0;
  double light_reference_distance_mm = 100.0;
  // Irradiance reaching every surface point regardless of the light.
  double ambient = 0.05;
  // Radiance of rays that hit nothing, in [0, 1].
  double background = 0.0;
  // Lens vignetting: gain = 1 - vignetting * (1 - cos^4(angle off axis)).
  double vignetting = 0.0;
  // Output encoding: grey = 255 * radiance^(1 / gamma).
  double gamma = 1.0;
  // Gaussian sensor noise added to the encoded grey levels (grey levels).
  double noise_stddev = 0.0;
  // Seed of the sensor noise; each pixel's noise depends only on (seed, frame,
  // pixel), never on the thread schedule.
  uint64_t seed = 0;
  // Worker threads over rows; 0 = std::thread::hardware_concurrency().
  int num_threads = 0;
  bool Check() const;
};

// The exposure pose of each of the supersampling^2 samples of a pixel
// (row-major), each pose used equally often; empty if num_poses does not
// divide supersampling^2.
std::vector<int> ExposureSchedule(int supersampling, int num_poses);

// Renders grey images of a scene through one camera. Keeps references to the
// scene, which must outlive the renderer.
class Renderer {
 public:
  // Throws anchorloc::Error if the options or the camera are invalid.
  Renderer(const SyntheticScene& scene, const Camera& camera, const RenderOptions& options);

  // Renders one 8-bit grey frame as the mean over exposure poses (one pose:
  // a sharp frame; several spread over the shutter time: motion blur).
  // If the pose count divides the samples per pixel (supersampling^2), each
  // sample is traced at one pose (ExposureSchedule), so blur costs no extra
  // rays; otherwise every sample is traced at every pose.
  // `frame_index` keys the sensor noise.
  Bitmap Render(const std::vector<Rigid3d>& exposure_cam_from_world, uint64_t frame_index) const;
  Bitmap Render(const Rigid3d& cam_from_world, uint64_t frame_index) const;

  // The world ray through a pixel position (COLMAP convention: the centre of
  // pixel (c, r) is (c + 0.5, r + 0.5)), starting at the camera centre.
  Ray PixelRay(const Rigid3d& cam_from_world, const Eigen::Vector2d& pixel) const;

  // Linear radiance (before vignetting, encoding and noise) seen along a ray
  // lit from `light_position`; options.background if it hits nothing.
  double TraceRadiance(const Ray& ray, const Eigen::Vector3d& light_position) const;

  const Camera& camera() const { return camera_; }
  const RenderOptions& options() const { return options_; }

 private:
  // Unit ray directions in the camera frame for every sample of every pixel,
  // row-major by pixel, then by sample; computed once because unprojection
  // through a distorted model is iterative.
  void PrecomputeSampleRays();
  void RenderRows(const std::vector<Rigid3d>& world_from_cams, uint64_t frame_index, int row_begin,
                  int row_end, Bitmap* bitmap) const;

  const SyntheticScene& scene_;
  Camera camera_;
  RenderOptions options_;
  std::vector<Eigen::Vector3f> sample_rays_in_cam_;
  std::vector<float> sample_gains_;  // vignetting gain per sample
};

}  // namespace anchorloc
