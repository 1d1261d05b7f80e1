// Synthetic 2D-3D correspondence sets with known pose, shared by the absolute
// pose tests, the pose refinement tests and the benchmarks.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/rigid3.h"
#include "scene/camera.h"

namespace anchorloc::test {

struct PoseScene {
  Camera camera;
  Rigid3d cam_from_world;
  std::vector<Eigen::Vector2d> points2D;  // Pixels.
  std::vector<Eigen::Vector3d> points3D;  // World.
  std::vector<char> is_inlier;
  double scene_size = 0.0;  // Bounding-box diagonal of points3D (meters).
};

// The default test camera: 1920x1080 SIMPLE_RADIAL, f = 1000 px, k = -0.05.
inline Camera DefaultPoseSceneCamera() {
  Camera camera = Camera::Create(1, CameraModelId::kSimpleRadial, 1000.0, 1920, 1080);
  camera.params[3] = -0.05;
  return camera;
}

// `camera` (1920x1080 pixels) at a random pose seeing num_points world points
// at depths [2, 12] m spread over the image. The last
// round(outlier_ratio * num_points) observations are replaced by random
// pixels at least 50 px from the true projection; inliers get Gaussian pixel
// noise of sigma noise_px.
inline PoseScene MakePoseScene(size_t num_points, double outlier_ratio, double noise_px,
                               uint64_t seed, const Camera& camera = DefaultPoseSceneCamera()) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  PoseScene scene;
  scene.camera = camera;
  scene.cam_from_world =
      Rigid3d(Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized(),
              Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
  const Rigid3d world_from_cam = scene.cam_from_world.Inverse();
  const size_t num_outliers = static_cast<size_t>(std::lround(outlier_ratio * num_points));
  Eigen::AlignedBox3d box;
  for (size_t i = 0; i < num_points; ++i) {
    const Eigen::Vector2d pixel(1920.0 * uniform(rng), 1080.0 * uniform(rng));
    const double depth = 2.0 + 10.0 * uniform(rng);
    const Eigen::Vector3d in_cam = depth * scene.camera.CamFromImg(pixel).homogeneous();
    scene.points3D.push_back(world_from_cam * in_cam);
    box.extend(scene.points3D.back());
    const bool inlier = i + num_outliers < num_points;
    scene.is_inlier.push_back(inlier);
    if (inlier) {
      const Eigen::Vector2d projected = scene.camera.ImgFromCam(in_cam);
      scene.points2D.push_back(projected + noise_px * Eigen::Vector2d(normal(rng), normal(rng)));
    } else {
      Eigen::Vector2d outlier;
      do {
        outlier = Eigen::Vector2d(1920.0 * uniform(rng), 1080.0 * uniform(rng));
      } while ((outlier - pixel).norm() < 50.0);
      scene.points2D.push_back(outlier);
    }
  }
  scene.scene_size = box.diagonal().norm();
  return scene;
}

// Angle of a.rotation^-1 * b.rotation in degrees.
inline double RotationErrorDeg(const Rigid3d& a, const Rigid3d& b) {
  return a.rotation.angularDistance(b.rotation) * 180.0 / M_PI;
}

// Distance between the camera centres.
inline double CenterError(const Rigid3d& a, const Rigid3d& b) {
  return (ProjectionCenter(a) - ProjectionCenter(b)).norm();
}

}  // namespace anchorloc::test
