// Synthetic trajectories and models shared by the eval tests.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "eval/trajectory.h"
#include "scene/reconstruction.h"
#include "util/error.h"

namespace anchorloc::test {

// Name of frame i as a video frame file: frame_000007.png.
inline std::string FrameName(size_t i) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "frame_%06zu.png", i);
  return buffer;
}

// A random rotation from a seeded generator.
inline Eigen::Quaterniond RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> normal(0, 1);
  Eigen::Quaterniond q(normal(*rng), normal(*rng), normal(*rng), normal(*rng));
  return q.normalized();
}

// A borescope-like path: a helix of radius 100 (mm), rising 30 per turn,
// cameras with random orientations; fixed seed.
inline Trajectory MakeHelixTrajectory(size_t num_frames, uint32_t seed = 7) {
  std::mt19937 rng(seed);
  Trajectory trajectory;
  for (size_t i = 0; i < num_frames; ++i) {
    const double angle = 2 * M_PI * static_cast<double>(i) / 60.0;
    const Eigen::Vector3d center(100 * std::cos(angle), 100 * std::sin(angle),
                                 30 * angle / (2 * M_PI));
    const Eigen::Quaterniond world_from_cam = RandomRotation(&rng);
    trajectory.Add(FrameName(i), Rigid3d(world_from_cam, center).Inverse());
  }
  return trajectory;
}

// A model holding the trajectory's frames as images of one pinhole camera,
// with image ids assigned as first_id, first_id + id_step, ...
inline Reconstruction MakeReconstruction(const Trajectory& trajectory, image_t first_id = 1,
                                         image_t id_step = 1) {
  Reconstruction reconstruction;
  Camera camera;
  camera.camera_id = 1;
  camera.model_id = CameraModelId::kPinhole;
  camera.width = 640;
  camera.height = 480;
  camera.params = {500, 500, 320, 240};
  reconstruction.AddCamera(camera);
  image_t image_id = first_id;
  for (const std::string& name : trajectory.Names()) {
    Image image;
    image.image_id = image_id;
    image.name = name;
    image.camera_id = 1;
    image.cam_from_world = *trajectory.Find(name);
    reconstruction.AddImage(image);
    image_id += id_step;
  }
  return reconstruction;
}

// The trajectory with each frame's world mapped by new_from_old (x' = s R x + t).
inline Trajectory TransformTrajectory(const Trajectory& trajectory, double scale,
                                      const Eigen::Quaterniond& rotation,
                                      const Eigen::Vector3d& translation) {
  Trajectory transformed;
  for (const std::string& name : trajectory.Names()) {
    const Rigid3d& cam_from_world = *trajectory.Find(name);
    const Eigen::Vector3d center = ProjectionCenter(cam_from_world);
    const Eigen::Quaterniond world_from_cam = cam_from_world.rotation.inverse();
    const Eigen::Vector3d new_center = scale * (rotation * center) + translation;
    transformed.Add(name, Rigid3d(rotation * world_from_cam, new_center).Inverse());
  }
  return transformed;
}

}  // namespace anchorloc::test
