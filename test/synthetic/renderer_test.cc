#include "synthetic/renderer.h"

#include <cmath>
#include <memory>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "synthetic/dark_centroid.h"
#include "synthetic/trajectory.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// The renderer's ray through a projected point must hit that point this closely (mm).
constexpr double kExactHitTolerance = 1e-6;

TexturePtr Constant(double albedo) { return std::make_shared<ConstantTexture>(albedo); }

// The inside of a box [-hx, hx] x [-hy, hy] x [0, h] (mm): no occluders, so
// every wall point in front of an inside camera is visible.
SyntheticScene MakeBox(double hx, double hy, double h, TexturePtr texture) {
  SyntheticScene scene;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(),
                        z = Eigen::Vector3d::UnitZ();
  auto add = [&](const Eigen::Vector3d& origin, const Eigen::Vector3d& normal,
                 const Eigen::Vector3d& u, double half_u, double half_v) {
    scene.AddSurface(std::make_shared<RectangleSurface>(SurfaceFrame::FromNormal(origin, normal, u),
                                                        half_u, half_v, texture));
  };
  add({0, 0, 0}, z, x, hx, hy);
  add({0, 0, h}, -z, x, hx, hy);
  add({0, hy, h / 2}, -y, x, hx, h / 2);
  add({0, -hy, h / 2}, y, -x, hx, h / 2);
  add({-hx, 0, h / 2}, x, y, hy, h / 2);
  add({hx, 0, h / 2}, -x, -y, hy, h / 2);
  return scene;
}

// A borescope-like camera: about 90 degrees horizontal field of view, barrel distortion.
Camera WideCamera() {
  Camera camera = Camera::Create(1, CameraModelId::kSimpleRadial, 160.0, 320, 240);
  camera.params[3] = -0.05;
  return camera;
}

RenderOptions NoiselessOptions() {
  RenderOptions options;
  options.ambient = 0.2;
  options.light_power = 0.5;
  options.light_reference_distance_mm = 200.0;
  options.num_threads = 2;
  return options;
}

TEST(Renderer, PixelRayFollowsColmapPixelConvention) {
  const SyntheticScene scene;
  const Camera camera = Camera::Create(1, CameraModelId::kPinhole, 100.0, 40, 30);
  const Renderer renderer(scene, camera, NoiselessOptions());
  const Rigid3d cam_from_world = LookAt({1, 2, 3}, {1, 12, 3}, {0, 0, 1});
  // The principal point (20, 15) is the corner shared by pixels (19..20, 14..15);
  // its ray is the optical axis.
  const Ray axis = renderer.PixelRay(cam_from_world, {20.0, 15.0});
  EXPECT_NEAR((axis.origin - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((axis.direction - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-12);
  // The centre of pixel (0, 0) is (0.5, 0.5): 19.5 px left of and 14.5 px above the axis.
  const Ray corner = renderer.PixelRay(cam_from_world, {0.5, 0.5});
  const Eigen::Vector3d expected = Eigen::Vector3d(-19.5 / 100.0, 1.0, 14.5 / 100.0).normalized();
  EXPECT_NEAR((corner.direction - expected).norm(), 0.0, 1e-12);
}

// Exact ground truth: a scene point projected with the true camera and pose is
// exactly where the renderer's ray through that pixel lands.
TEST(Renderer, RayThroughProjectedPointHitsIt) {
  const SyntheticScene scene = MakeBox(300, 250, 300, Constant(0.5));
  const Camera camera = WideCamera();
  const Renderer renderer(scene, camera, NoiselessOptions());
  std::mt19937 random(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int num_checked = 0;
  for (int pose_index = 0; pose_index < 5; ++pose_index) {
    const Eigen::Vector3d eye(100 * unit(random), 100 * unit(random), 150 + 50 * unit(random));
    const Eigen::Vector3d target(250 * unit(random), 200 * unit(random), 150 + 100 * unit(random));
    const Rigid3d cam_from_world = LookAt(eye, target, {0.2 * unit(random), 0.2, 1.0});
    for (int k = 0; k < 2000; ++k) {
      const int surface_index = k % 6;
      const Surface& surface = scene.GetSurface(surface_index);
      // Uniform over the smallest wall's extent; all walls contain it.
      const Eigen::Vector2d uv(249.0 * unit(random), 149.0 * unit(random));
      const Eigen::Vector3d point = surface.PointAt(uv);
      const Eigen::Vector3d point_in_cam = cam_from_world * point;
      if (point_in_cam.z() <= 0.0) continue;
      // Beyond normalized radius 1/sqrt(-3k) = 2.58 the radial model folds
      // back: such points land inside the image but are not what it shows.
      if (point_in_cam.hnormalized().norm() > 2.0) continue;
      const Eigen::Vector2d pixel = camera.ImgFromCam(point_in_cam);
      if (pixel.x() < 0 || pixel.y() < 0 || pixel.x() >= 320 || pixel.y() >= 240) continue;
      const std::optional<SurfaceHit> hit =
          scene.Intersect(renderer.PixelRay(cam_from_world, pixel));
      ASSERT_TRUE(hit.has_value());
      EXPECT_EQ(hit->surface_index, surface_index);
      EXPECT_NEAR((hit->point - point).norm(), 0.0, kExactHitTolerance);
      EXPECT_NEAR((hit->uv - uv).norm(), 0.0, kExactHitTolerance);
      ++num_checked;
    }
  }
  EXPECT_GT(num_checked, 1000);
}

// Largest distance (px) between a rendered marker's dark centroid and the
// projection of its centre, over a 7 x 5 grid of markers (dark 8 mm discs on
// bright 20 mm rings) on a wall 300 mm ahead, for markers fully in view.
double MaxMarkerError(const Camera& camera, const Rigid3d& cam_from_world,
                      const RenderOptions& options) {
  std::vector<DiscDecal> decals;
  std::vector<Eigen::Vector2d> centers;
  for (int i = -3; i <= 3; ++i) {
    for (int j = -2; j <= 2; ++j) {
      // Irregular offsets put the markers at varied sub-pixel positions.
      const Eigen::Vector2d center(60.0 * i + 3.3 * j, 60.0 * j - 2.1 * i);
      centers.push_back(center);
      decals.push_back({center, 20.0, 0.9});
      decals.push_back({center, 8.0, 0.05});
    }
  }
  SyntheticScene scene;
  const int wall = scene.AddSurface(std::make_shared<RectangleSurface>(
      SurfaceFrame::FromNormal({0, 300, 0}, {0, -1, 0}, {1, 0, 0}), 400.0, 300.0,
      std::make_shared<DiscDecalTexture>(Constant(0.6), decals)));
  const Bitmap bitmap = Renderer(scene, camera, options).Render(cam_from_world, 0);
  double max_error = 0.0;
  int num_checked = 0;
  for (const Eigen::Vector2d& uv : centers) {
    const Eigen::Vector3d point_in_cam = cam_from_world * scene.GetSurface(wall).PointAt(uv);
    const Eigen::Vector2d pixel = camera.ImgFromCam(point_in_cam);
    // At ~300 mm the dark disc is ~4.3 px in radius, the bright ring ~10.7 px;
    // the window (12 mm) lies inside the ring.
    const double radius_px = 12.0 * camera.MeanFocalLength() / point_in_cam.z();
    if (pixel.x() < radius_px + 2 || pixel.y() < radius_px + 2 ||
        pixel.x() > camera.width - radius_px - 2 || pixel.y() > camera.height - radius_px - 2) {
      continue;
    }
    max_error = std::max(max_error, (test::DarkCentroid(bitmap, pixel, radius_px) - pixel).norm());
    ++num_checked;
  }
  EXPECT_GE(num_checked, 20);
  return max_error;
}

// A rendered marker is centred on the projection of its centre, in the
// realistic setting (oblique view, SIMPLE_RADIAL, light falloff, vignetting,
// gamma, noise, 2x2 samples). Tolerance 0.25 px: seen 0.14 px, mostly edge
// aliasing bent by the gamma curve; a half-pixel convention error (0.71 px) fails.
TEST(Renderer, MarkerImagedAtItsProjection) {
  constexpr double kCentroidTolerancePx = 0.25;
  RenderOptions options = NoiselessOptions();
  options.noise_stddev = 1.0;
  options.vignetting = 0.3;
  options.gamma = 2.2;
  const Rigid3d cam_from_world = LookAt({-37.3, 0, 12.1}, {20, 300, -15}, {0.1, 0, 1});
  EXPECT_LT(MaxMarkerError(WideCamera(), cam_from_world, options), kCentroidTolerancePx);
}

// The same with flat light, linear encoding and 8x8 samples, head-on through
// a pinhole: the centroid is then unbiased to 0.02 px (seen 0.007 px).
TEST(Renderer, MarkerImagedAtItsProjectionPrecisely) {
  constexpr double kCentroidTolerancePx = 0.02;
  RenderOptions options;
  options.light_power = 0.0;
  options.ambient = 1.0;
  options.supersampling = 8;
  const Camera camera = Camera::Create(1, CameraModelId::kSimplePinhole, 160.0, 320, 240);
  const Rigid3d cam_from_world = LookAt({0.37, 0, 0.21}, {0.37, 300, 0.21}, {0, 0, 1});
  EXPECT_LT(MaxMarkerError(camera, cam_from_world, options), kCentroidTolerancePx);
}

TEST(Renderer, DeterministicForAnyThreadCount) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = 20.0;
  const SyntheticScene scene = MakeBox(300, 250, 300, std::make_shared<FbmNoiseTexture>(noise));
  RenderOptions options = NoiselessOptions();
  options.noise_stddev = 3.0;
  options.seed = 42;
  const Rigid3d cam_from_world = LookAt({0, 0, 150}, {100, 250, 100}, {0, 0, 1});
  std::vector<Bitmap> bitmaps;
  for (const int num_threads : {1, 2, 3}) {
    options.num_threads = num_threads;
    bitmaps.push_back(Renderer(scene, WideCamera(), options).Render(cam_from_world, 5));
  }
  EXPECT_EQ(bitmaps[0].data, bitmaps[1].data);
  EXPECT_EQ(bitmaps[0].data, bitmaps[2].data);
  const Renderer renderer(scene, WideCamera(), options);
  EXPECT_NE(renderer.Render(cam_from_world, 6).data, bitmaps[0].data);  // other frame's noise
  options.seed = 43;
  EXPECT_NE(Renderer(scene, WideCamera(), options).Render(cam_from_world, 5).data, bitmaps[0].data);
}

TEST(Renderer, SensorNoiseHasTheRequestedSpread) {
  const SyntheticScene empty;
  RenderOptions options;
  options.background = 0.5;
  options.noise_stddev = 4.0;
  options.seed = 3;
  const Bitmap bitmap = Renderer(empty, WideCamera(), options).Render(Rigid3d(), 0);
  double sum = 0.0, sum_squared = 0.0;
  for (const uint8_t value : bitmap.data) {
    sum += value;
    sum_squared += static_cast<double>(value) * value;
  }
  const double count = static_cast<double>(bitmap.data.size());
  const double mean = sum / count;
  const double stddev = std::sqrt(sum_squared / count - mean * mean);
  // 76800 samples: the mean is known to +-0.05, the spread to about 1%;
  // rounding to integers adds 1/12 to the variance.
  EXPECT_NEAR(mean, 127.5, 0.1);
  EXPECT_NEAR(stddev, std::sqrt(16.0 + 1.0 / 12.0), 0.1);
}

TEST(Renderer, InverseSquareAndCosineLighting) {
  SyntheticScene scene;
  scene.AddSurface(std::make_shared<RectangleSurface>(
      SurfaceFrame::FromNormal({0, 0, 100}, {0, 0, -1}, {1, 0, 0}), 1e4, 1e4, Constant(0.5)));
  scene.AddSurface(std::make_shared<RectangleSurface>(
      SurfaceFrame::FromNormal({0, 0, -200}, {0, std::sin(M_PI / 3), std::cos(M_PI / 3)},
                               {1, 0, 0}),
      1e4, 1e4, Constant(0.5)));
  RenderOptions options;
  options.ambient = 0.0;
  options.light_power = 2.0;
  options.light_reference_distance_mm = 100.0;
  const Renderer renderer(scene, WideCamera(), options);
  Ray up;
  up.direction = Eigen::Vector3d::UnitZ();
  // Frontal at the reference distance: albedo * light_power.
  EXPECT_NEAR(renderer.TraceRadiance(up, up.origin), 0.5 * 2.0, 1e-12);
  up.origin = Eigen::Vector3d(0, 0, -100);  // twice as far: a quarter
  EXPECT_NEAR(renderer.TraceRadiance(up, up.origin), 0.5 * 2.0 / 4.0, 1e-12);
  // The tilted plane, 200 mm away, lit at 60 degrees incidence.
  Ray down;
  down.direction = -Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(renderer.TraceRadiance(down, down.origin), 0.5 * 2.0 * 0.5 / 4.0, 1e-12);
}

TEST(Renderer, VignettingFollowsCosineFourth) {
  const SyntheticScene empty;
  RenderOptions options;
  options.background = 1.0;
  options.vignetting = 0.8;
  options.supersampling = 1;
  const Camera camera = Camera::Create(1, CameraModelId::kPinhole, 160.0, 320, 240);
  const Bitmap bitmap = Renderer(empty, camera, options).Render(Rigid3d(), 0);
  for (const auto& [column, row] : {std::pair{160, 120}, std::pair{0, 0}, std::pair{319, 100}}) {
    const Eigen::Vector3d ray =
        Eigen::Vector3d((column + 0.5 - 160.0) / 160.0, (row + 0.5 - 120.0) / 160.0, 1.0)
            .normalized();
    const double expected = 255.0 * (1.0 - 0.8 * (1.0 - std::pow(ray.z(), 4)));
    EXPECT_NEAR(bitmap.At(column, row), expected, 0.5 + 1e-6) << column << "," << row;
  }
}

TEST(Renderer, MotionBlurAveragesExposurePoses) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = 15.0;
  const SyntheticScene scene = MakeBox(300, 250, 300, std::make_shared<FbmNoiseTexture>(noise));
  RenderOptions options = NoiselessOptions();  // no clamping: radiance stays below 1
  // One sample per pixel: 2 poses do not divide it, so every sample is
  // traced at both poses and the frame is exactly their mean.
  options.supersampling = 1;
  const Renderer renderer(scene, WideCamera(), options);
  const Rigid3d a = LookAt({0, 0, 150}, {0, 250, 150}, {0, 0, 1});
  const Rigid3d b = LookAt({20, 0, 150}, {30, 250, 150}, {0, 0, 1});
  const Bitmap sharp_a = renderer.Render(a, 0);
  const Bitmap sharp_b = renderer.Render(b, 0);
  EXPECT_EQ(renderer.Render(std::vector<Rigid3d>{a, a}, 0).data, sharp_a.data);
  const Bitmap blurred = renderer.Render(std::vector<Rigid3d>{a, b}, 0);
  int num_changed = 0;
  for (size_t i = 0; i < blurred.data.size(); ++i) {
    // Each sharp value was rounded, so the mean of two is off by at most 1.
    EXPECT_NEAR(blurred.data[i], 0.5 * (sharp_a.data[i] + sharp_b.data[i]), 1.0);
    if (blurred.data[i] != sharp_a.data[i]) ++num_changed;
  }
  EXPECT_GT(num_changed, static_cast<int>(blurred.data.size() / 2));
  const CameraTrajectory trajectory = [&](double t) { return InterpolatePose(a, b, t); };
  const std::vector<Rigid3d> poses = ExposurePoses(trajectory, 0.5, 0.5, 4);
  ASSERT_EQ(poses.size(), 4u);
  EXPECT_NEAR(ProjectionCenter(poses[0]).x(), 20.0 * 0.3125, 1e-9);  // t = 0.3125
  EXPECT_NEAR(ProjectionCenter(poses[3]).x(), 20.0 * 0.6875, 1e-9);  // t = 0.6875
}

TEST(ExposureSchedule, EveryPoseEquallyOftenAndSpread) {
  for (int n = 1; n <= 4; ++n) {
    for (int num_poses = 1; num_poses <= n * n; ++num_poses) {
      const std::vector<int> schedule = ExposureSchedule(n, num_poses);
      if ((n * n) % num_poses != 0) {
        EXPECT_TRUE(schedule.empty()) << n << " " << num_poses;
        continue;
      }
      ASSERT_EQ(schedule.size(), static_cast<size_t>(n * n));
      std::vector<int> counts(num_poses, 0);
      for (const int pose : schedule) ++counts.at(pose);
      for (const int count : counts) EXPECT_EQ(count, n * n / num_poses);
      if (num_poses == n && n > 1) {  // a Latin square: each row and column sees every pose
        for (int i = 0; i < n; ++i) {
          std::vector<int> in_row(n, 0), in_column(n, 0);
          for (int j = 0; j < n; ++j) {
            ++in_row.at(schedule[i * n + j]);
            ++in_column.at(schedule[j * n + i]);
          }
          for (int j = 0; j < n; ++j) EXPECT_EQ(in_row[j] + in_column[j], 2);
        }
      }
    }
  }
  EXPECT_EQ(ExposureSchedule(2, 2), (std::vector<int>{0, 1, 1, 0}));  // a checkerboard
}

// With 2 x 2 samples and 2 poses each sample is traced once, at one pose:
// the frame is the two sharp frames' mean up to sampling (seen: mean
// difference 0.28 grey levels; bound 1), at the cost of a sharp frame.
TEST(Renderer, InterleavedMotionBlurApproximatesTheMean) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = 15.0;
  const SyntheticScene scene = MakeBox(300, 250, 300, std::make_shared<FbmNoiseTexture>(noise));
  const Renderer renderer(scene, WideCamera(), NoiselessOptions());
  const Rigid3d a = LookAt({0, 0, 150}, {0, 250, 150}, {0, 0, 1});
  const Rigid3d b = LookAt({20, 0, 150}, {30, 250, 150}, {0, 0, 1});
  const Bitmap sharp_a = renderer.Render(a, 0);
  const Bitmap sharp_b = renderer.Render(b, 0);
  const Bitmap blurred = renderer.Render(std::vector<Rigid3d>{a, b}, 0);
  double sum_difference = 0.0;
  for (size_t i = 0; i < blurred.data.size(); ++i) {
    sum_difference += std::abs(blurred.data[i] - 0.5 * (sharp_a.data[i] + sharp_b.data[i]));
  }
  EXPECT_LT(sum_difference / blurred.data.size(), 1.0);
  EXPECT_EQ(renderer.Render(std::vector<Rigid3d>{a, a}, 0).data, sharp_a.data);
}

TEST(Renderer, RejectsInvalidInput) {
  const SyntheticScene scene;
  RenderOptions options;
  options.supersampling = 0;
  EXPECT_THROW(Renderer(scene, WideCamera(), options), Error);
  Camera no_params = WideCamera();
  no_params.params.pop_back();
  EXPECT_THROW(Renderer(scene, no_params, RenderOptions()), Error);
  const Renderer renderer(scene, WideCamera(), RenderOptions());
  EXPECT_THROW(renderer.Render(std::vector<Rigid3d>{}, 0), Error);
}

TEST(LookAt, CameraLooksAtTargetWithImageYDown) {
  const Rigid3d cam_from_world = LookAt({1, 2, 3}, {1, 12, 3}, {0, 0, 1});
  const Eigen::Vector3d target_in_cam = cam_from_world * Eigen::Vector3d(1, 12, 3);
  EXPECT_NEAR((target_in_cam - Eigen::Vector3d(0, 0, 10)).norm(), 0.0, 1e-12);
  const Eigen::Vector3d above_in_cam = cam_from_world * Eigen::Vector3d(1, 12, 4);
  EXPECT_LT(above_in_cam.y(), 0.0);  // world up is image up (y down)
  const Eigen::Vector3d right_in_cam = cam_from_world * Eigen::Vector3d(2, 12, 3);
  EXPECT_GT(right_in_cam.x(), 0.0);
  EXPECT_THROW(LookAt({0, 0, 0}, {0, 0, 5}, {0, 0, 1}), Error);
}

}  // namespace
}  // namespace anchorloc
