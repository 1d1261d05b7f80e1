#include "synthetic/renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "synthetic/random.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool RenderOptions::Check() const {
  CHECK_OPTION_GE(supersampling, 1);
  CHECK_OPTION_LE(supersampling, 16);
  CHECK_OPTION_GE(light_power, 0.0);
  CHECK_OPTION_GT(light_reference_distance_mm, 0.0);
  CHECK_OPTION_GE(ambient, 0.0);
  CHECK_OPTION_GE(background, 0.0);
  CHECK_OPTION_LE(background, 1.0);
  CHECK_OPTION_GE(vignetting, 0.0);
  CHECK_OPTION_LE(vignetting, 1.0);
  CHECK_OPTION_GT(gamma, 0.0);
  CHECK_OPTION_GE(noise_stddev, 0.0);
  CHECK_OPTION_GE(num_threads, 0);
  return true;
}

Renderer::Renderer(const SyntheticScene& scene, const Camera& camera, const RenderOptions& options)
    : scene_(scene), camera_(camera), options_(options) {
  ThrowIfInvalid(options, "RenderOptions");
  if (camera.width == 0 || camera.height == 0 || !camera.HasValidParams()) {
    ThrowError("Renderer: camera ", camera.camera_id, " has no size or wrong parameters");
  }
  PrecomputeSampleRays();
}

void Renderer::PrecomputeSampleRays() {
  const int n = options_.supersampling;
  const size_t num_samples = static_cast<size_t>(camera_.width) * camera_.height * n * n;
  sample_rays_in_cam_.resize(num_samples);
  sample_gains_.resize(num_samples);
  size_t index = 0;
  for (uint64_t row = 0; row < camera_.height; ++row) {
    for (uint64_t column = 0; column < camera_.width; ++column) {
      for (int sy = 0; sy < n; ++sy) {
        for (int sx = 0; sx < n; ++sx, ++index) {
          const Eigen::Vector2d pixel(static_cast<double>(column) + (sx + 0.5) / n,
                                      static_cast<double>(row) + (sy + 0.5) / n);
          const Eigen::Vector3d ray = camera_.CamFromImg(pixel).homogeneous().normalized();
          const double cos_angle = ray.z();
          const double cos4 = cos_angle * cos_angle * cos_angle * cos_angle;
          sample_rays_in_cam_[index] = ray.cast<float>();
          sample_gains_[index] = static_cast<float>(1.0 - options_.vignetting * (1.0 - cos4));
        }
      }
    }
  }
}

Ray Renderer::PixelRay(const Rigid3d& cam_from_world, const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d ray_in_cam = camera_.CamFromImg(pixel).homogeneous().normalized();
  Ray ray;
  ray.origin = ProjectionCenter(cam_from_world);
  ray.direction = (cam_from_world.rotation.inverse() * ray_in_cam).normalized();
  return ray;
}

double Renderer::TraceRadiance(const Ray& ray, const Eigen::Vector3d& light_position) const {
  const std::optional<SurfaceHit> hit = scene_.Intersect(ray);
  if (!hit) return options_.background;
  const double albedo = scene_.GetSurface(hit->surface_index).texture().Albedo(hit->uv);
  const Eigen::Vector3d to_light = light_position - hit->point;
  const double distance_squared = to_light.squaredNorm();
  double irradiance = options_.ambient;
  if (distance_squared > 0.0) {
    const double cos_incidence =
        std::max(0.0, hit->normal.dot(to_light) / std::sqrt(distance_squared));
    const double reference = options_.light_reference_distance_mm;
    irradiance += options_.light_power * cos_incidence * reference * reference / distance_squared;
  }
  return albedo * irradiance;
}

std::vector<int> ExposureSchedule(int supersampling, int num_poses) {
  const int samples_per_pixel = supersampling * supersampling;
  std::vector<int> schedule;
  if (num_poses <= 0 || samples_per_pixel % num_poses != 0) return schedule;
  // (sx, sy) -> sx * n + (sx + sy) mod n is a permutation of 0 .. n^2 - 1
  // that puts neighbouring samples at different times (a Latin square for
  // num_poses = n), so each pose gets n^2 / num_poses samples spread over
  // the pixel instead of one band of it.
  for (int sy = 0; sy < supersampling; ++sy) {
    for (int sx = 0; sx < supersampling; ++sx) {
      schedule.push_back((sx * supersampling + (sx + sy) % supersampling) % num_poses);
    }
  }
  return schedule;
}

void Renderer::RenderRows(const std::vector<Rigid3d>& world_from_cams, uint64_t frame_index,
                          int row_begin, int row_end, Bitmap* bitmap) const {
  const int n = options_.supersampling;
  const int samples_per_pixel = n * n;
  const std::vector<int> schedule = ExposureSchedule(n, static_cast<int>(world_from_cams.size()));
  const double inverse_count =
      1.0 / (schedule.empty() ? samples_per_pixel * world_from_cams.size() : samples_per_pixel);
  const double inverse_gamma = 1.0 / options_.gamma;
  const uint64_t frame_key = HashCombine(options_.seed, frame_index);
  std::vector<Eigen::Matrix3d> rotations;
  for (const Rigid3d& world_from_cam : world_from_cams) {
    rotations.push_back(world_from_cam.rotation.toRotationMatrix());
  }
  auto trace = [&](size_t sample, size_t pose) {
    Ray ray;
    ray.origin = world_from_cams[pose].translation;  // the light sits here too
    ray.direction = rotations[pose] * sample_rays_in_cam_[sample].cast<double>();
    return sample_gains_[sample] * TraceRadiance(ray, ray.origin);
  };
  for (int row = row_begin; row < row_end; ++row) {
    for (int column = 0; column < bitmap->width; ++column) {
      const size_t pixel_index = static_cast<size_t>(row) * bitmap->width + column;
      const size_t first_sample = pixel_index * samples_per_pixel;
      double sum = 0.0;
      if (!schedule.empty()) {
        for (int s = 0; s < samples_per_pixel; ++s) sum += trace(first_sample + s, schedule[s]);
      } else {
        for (size_t pose = 0; pose < world_from_cams.size(); ++pose) {
          for (int s = 0; s < samples_per_pixel; ++s) sum += trace(first_sample + s, pose);
        }
      }
      const double radiance = std::min(1.0, std::max(0.0, sum * inverse_count));
      double value = 255.0 * std::pow(radiance, inverse_gamma);
      if (options_.noise_stddev > 0.0) {
        KeyedRandom random(HashCombine(frame_key, pixel_index));
        value += options_.noise_stddev * random.Gaussian();
      }
      bitmap->data[pixel_index] =
          static_cast<uint8_t>(std::lround(std::min(255.0, std::max(0.0, value))));
    }
  }
}

Bitmap Renderer::Render(const std::vector<Rigid3d>& exposure_cam_from_world,
                        uint64_t frame_index) const {
  if (exposure_cam_from_world.empty()) ThrowError("Renderer::Render: no exposure pose");
  std::vector<Rigid3d> world_from_cams;
  for (const Rigid3d& cam_from_world : exposure_cam_from_world) {
    world_from_cams.push_back(cam_from_world.Inverse());
  }
  Bitmap bitmap(static_cast<int>(camera_.width), static_cast<int>(camera_.height), 1);
  int num_threads = options_.num_threads > 0
                        ? options_.num_threads
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  num_threads = std::min(num_threads, bitmap.height);
  // Rows are handed out one at a time so uneven scene depth balances out;
  // the pixels do not depend on which thread renders them.
  std::atomic<int> next_row{0};
  auto worker = [&]() {
    for (int row = next_row++; row < bitmap.height; row = next_row++) {
      RenderRows(world_from_cams, frame_index, row, row + 1, &bitmap);
    }
  };
  std::vector<std::thread> threads;
  for (int i = 1; i < num_threads; ++i) threads.emplace_back(worker);
  worker();
  for (std::thread& thread : threads) thread.join();
  return bitmap;
}

Bitmap Renderer::Render(const Rigid3d& cam_from_world, uint64_t frame_index) const {
  return Render(std::vector<Rigid3d>{cam_from_world}, frame_index);
}

}  // namespace anchorloc
