// Synthetic trajectories and models shared by the eval tests.
#pragma once

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "eval/trajectory.h"
#include "scene/camera.h"
#include "scene/database.h"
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

// Camera i of an arc of radius 10 about the origin, 8 degrees apart, looking
// at the origin (frames 0 to 7 span 56 degrees).
inline Rigid3d ArcCamFromWorld(int i) {
  const double angle = (8.0 * i - 28.0) * M_PI / 180.0;
  const Eigen::Vector3d centre(10 * std::sin(angle), 0.5 * std::cos(3.0 * angle),
                               -10 * std::cos(angle));
  const Eigen::Vector3d z = -centre.normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, z.cross(x), z;
  const Eigen::Quaterniond rotation(world_from_cam.transpose());
  return Rigid3d(rotation, -(rotation * centre));
}

// The first num_images arc cameras as truth, named FrameName(i).
inline Trajectory ArcTrajectory(int num_images) {
  Trajectory truth;
  for (int i = 0; i < num_images; ++i) truth.Add(FrameName(i), ArcCamFromWorld(i));
  return truth;
}

// A database of the arc's first num_images images (ids 1.., names prefix +
// FrameName(i), one SIMPLE_RADIAL camera of focal length 400 px, 640x480):
// 300 random points in [-2, 2]^3, seen by all, keypoints with 0.3 px noise
// (seed 5); every pair stores the matches of its points as verified
// inliers, 300 for pairs 1 or 2 apart, 100 for pairs further apart, 20 for
// the pair (0, 7).
inline void WriteArcDatabase(const std::filesystem::path& path, int num_images,
                             const std::string& prefix = "") {
  Database database = Database::Open(path, Database::Mode::kReadWrite);
  database.WriteCamera(Camera::Create(1, CameraModelId::kSimpleRadial, 400, 640, 480), true);
  const Camera camera = database.ReadCamera(1);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> coordinate(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Eigen::Vector3d> points(300);
  for (Eigen::Vector3d& point : points) point = {coordinate(rng), coordinate(rng), coordinate(rng)};
  for (int i = 0; i < num_images; ++i) {
    DatabaseImage image;
    image.image_id = i + 1;
    image.name = prefix + FrameName(i);
    image.camera_id = 1;
    database.WriteImage(image, true);
    FeatureKeypoints keypoints;
    keypoints.xy.resize(points.size(), 2);
    for (size_t p = 0; p < points.size(); ++p) {
      const Eigen::Vector2d pixel = camera.ImgFromCam(ArcCamFromWorld(i) * points[p]);
      keypoints.xy(p, 0) = static_cast<float>(pixel.x() + noise(rng));
      keypoints.xy(p, 1) = static_cast<float>(pixel.y() + noise(rng));
    }
    database.WriteKeypoints(i + 1, keypoints);
  }
  for (int i = 0; i < num_images; ++i) {
    for (int j = i + 1; j < num_images; ++j) {
      TwoViewGeometry geometry;
      geometry.config = TwoViewGeometryConfig::kCalibrated;
      const int num_matches = j - i >= 3 ? (i == 0 && j == 7 ? 20 : 100) : 300;
      geometry.inlier_matches.resize(num_matches, 2);
      for (int m = 0; m < num_matches; ++m) geometry.inlier_matches.row(m) << m, m;
      database.WriteTwoViewGeometry(i + 1, j + 1, geometry);
    }
  }
}

// `cam_from_world` turned by `degrees` about `axis` (camera coordinates) about its own
// centre, as a wrong rotation in a truth file is.
inline Rigid3d TurnedAboutItsCentre(const Rigid3d& cam_from_world, double degrees,
                                    const Eigen::Vector3d& axis) {
  const Eigen::Vector3d centre = cam_from_world.Inverse().translation;
  const Eigen::Quaterniond rotation =
      Eigen::AngleAxisd(degrees * M_PI / 180.0, axis.normalized()) * cam_from_world.rotation;
  return Rigid3d(rotation, -(rotation * centre));
}

}  // namespace anchorloc::test
