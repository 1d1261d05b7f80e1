// A synthetic annular chamber for the registration tests, built in code: the
// outer wall of a ring carries a texture that repeats 20 times around the
// axis (identical "swirlers": a point and its 19 copies share one descriptor),
// two reference passes and one query pass of cameras run around the ring
// looking at the wall. Keypoints are exact projections plus noise, with
// clutter; a database holds features and verified matches built from the
// true correspondences (by pattern point, so pairs 18 degrees apart match
// as well as true neighbours do, as repeated parts would).
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "features/test_descriptors.h"
#include "scene/database.h"
#include "scene/reconstruction.h"
#include "util/error.h"

namespace anchorloc::test {

struct RingSceneOptions {
  int num_copies = 20;               // repeats of the pattern around the ring
  int num_pattern_points = 700;      // points per copy (one 18-degree sector)
  double wall_radius = 200.0;        // mm
  double wall_half_height = 40.0;    // mm
  double camera_radius = 150.0;      // mm: cameras 50 mm from the wall
  int num_reference_per_pass = 120;  // two passes around the full ring
  int num_query = 80;
  double query_start_deg = 10.0;  // query pass covers 10..130 degrees
  double query_step_deg = 1.5;
  double keypoint_noise_px = 0.3;
  double clutter_ratio = 0.2;          // unmatched keypoints per real one
  int num_true_retrieval = 4;          // reference partners in the database
  int num_wrong_retrieval = 6;         // partners one or two copies away
  double reference_point_ratio = 0.7;  // tracks the reference model reconstructed
  // Query frames [blank_begin, blank_end) see nothing (200 clutter keypoints).
  int blank_begin = -1;
  int blank_end = -1;
  // A query frame whose database pairs are only with later query frames.
  int isolated_query = -1;
  // Query frames [weak_begin, weak_end) are weak (a texture-poor stretch):
  // their database pairs are with each other (the next two frames, all
  // matches) and with weak_num_true_partners reference images and
  // weak_num_wrong_partners one copy round the ring, weak_max_matches
  // matches each (spread over the matches); none with the other frames.
  int weak_begin = -1;
  int weak_end = -1;
  int weak_num_true_partners = 1;
  int weak_num_wrong_partners = 0;
  int weak_max_matches = 20;
  // Weak frames from this one on have no pairs with reference images.
  int weak_unmatched_begin = -1;
  // Query frames from turn_begin on look turn_yaw_deg further along the ring
  // (the probe turns suddenly between turn_begin - 1 and turn_begin).
  int turn_begin = -1;
  double turn_yaw_deg = 0.0;
  // Query frames [dash_begin, dash_end) are each dash_step_deg round the
  // ring from the frame before (a dash between two stretches at the usual
  // pace).
  int dash_begin = -1;
  int dash_end = -1;
  double dash_step_deg = 0.0;
  uint32_t seed = 7;
};

struct RingScene {
  RingSceneOptions options;
  Camera camera;
  Reconstruction reference;  // reference images and points
  std::vector<image_t> reference_ids;
  std::vector<image_t> query_ids;
  std::vector<std::string> query_names;  // in time order
  std::map<std::string, Rigid3d> truth;  // every image's true pose
  std::vector<Eigen::Vector3d> points;   // all wall points (copy-major)
  // Per image: keypoint i sees point keypoint_point[i] (-1 for clutter).
  std::map<image_t, std::vector<int>> keypoint_point;
  std::map<image_t, FeatureKeypoints> keypoints;
  std::map<image_t, FeatureDescriptors> descriptors;
};

// cam_from_world of a camera at ring angle `deg`, height z, looking at the
// wall (radially outward) with a yaw offset.
inline Rigid3d RingCameraPose(double deg, double radius, double z, double yaw_deg = 0.0) {
  const double angle = deg * M_PI / 180.0;
  const double yaw = yaw_deg * M_PI / 180.0;
  const Eigen::Vector3d radial(std::cos(angle), std::sin(angle), 0.0);
  const Eigen::Vector3d tangent(-std::sin(angle), std::cos(angle), 0.0);
  const Eigen::Vector3d forward = std::cos(yaw) * radial + std::sin(yaw) * tangent;
  const Eigen::Vector3d down(0.0, 0.0, -1.0);
  const Eigen::Vector3d right = down.cross(forward);
  Eigen::Matrix3d cam_from_world_rotation;
  cam_from_world_rotation.row(0) = right.transpose();
  cam_from_world_rotation.row(1) = down.transpose();
  cam_from_world_rotation.row(2) = forward.transpose();
  const Eigen::Quaterniond rotation(cam_from_world_rotation);
  const Eigen::Vector3d center = radius * radial + Eigen::Vector3d(0, 0, z);
  return Rigid3d(rotation, rotation * -center);
}

// The rotation by `deg` about the ring axis (z) as a world transform.
inline Rigid3d RingRotation(double deg) {
  return Rigid3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d::Zero());
}

namespace internal {

// Keypoints, descriptors and point ids of one view.
inline void ObserveRing(RingScene* scene, image_t image_id, const Rigid3d& cam_from_world,
                        const FeatureDescriptors& pattern_descriptors, std::mt19937* rng,
                        bool blank = false) {
  std::normal_distribution<double> noise(0.0, scene->options.keypoint_noise_px);
  std::vector<Eigen::Vector2d> xy;
  std::vector<int> ids;
  for (size_t p = 0; p < (blank ? 0 : scene->points.size()); ++p) {
    const Eigen::Vector3d in_cam = cam_from_world * scene->points[p];
    if (in_cam.z() < 10.0 || in_cam.z() > 90.0) continue;
    const Eigen::Vector2d pixel = scene->camera.ImgFromCam(in_cam);
    if (pixel.x() < 2 || pixel.y() < 2 || pixel.x() > scene->camera.width - 2 ||
        pixel.y() > scene->camera.height - 2) {
      continue;
    }
    xy.push_back(pixel + Eigen::Vector2d(noise(*rng), noise(*rng)));
    ids.push_back(static_cast<int>(p));
  }
  std::uniform_real_distribution<double> u(0.0, static_cast<double>(scene->camera.width));
  std::uniform_real_distribution<double> v(0.0, static_cast<double>(scene->camera.height));
  const int num_clutter = blank ? 200 : static_cast<int>(scene->options.clutter_ratio * ids.size());
  for (int i = 0; i < num_clutter; ++i) {
    xy.emplace_back(u(*rng), v(*rng));
    ids.push_back(-1);
  }
  // Shuffle so that keypoint order carries no information.
  std::vector<size_t> order(ids.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), *rng);
  FeatureKeypoints keypoints;
  keypoints.xy.resize(static_cast<Eigen::Index>(ids.size()), 2);
  FeatureDescriptors descriptors = RandomDescriptors(static_cast<int>(ids.size()), rng);
  std::vector<int> shuffled_ids(ids.size());
  const int num_pattern = scene->options.num_pattern_points;
  for (size_t k = 0; k < order.size(); ++k) {
    const size_t i = order[k];
    keypoints.xy(k, 0) = static_cast<float>(xy[i].x());
    keypoints.xy(k, 1) = static_cast<float>(xy[i].y());
    shuffled_ids[k] = ids[i];
    if (ids[i] >= 0) {
      const Eigen::Matrix<uint8_t, 1, 128> base = pattern_descriptors.row(ids[i] % num_pattern);
      descriptors.row(k) = PerturbDescriptor(base, 3, rng);
    }
  }
  scene->keypoint_point[image_id] = shuffled_ids;
  scene->keypoints[image_id] = keypoints;
  scene->descriptors[image_id] = descriptors;
}

}  // namespace internal

// Builds the scene: points, poses, features and the reference model (points
// seen by at least two reference images, at their true positions).
inline RingScene MakeRingScene(const RingSceneOptions& options = RingSceneOptions()) {
  RingScene scene;
  scene.options = options;
  std::mt19937 rng(options.seed);
  scene.camera = Camera::Create(1, CameraModelId::kSimplePinhole, 250.0, 320, 240);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double sector = 2.0 * M_PI / options.num_copies;
  std::vector<Eigen::Vector2d> pattern;  // (angle within sector, z)
  for (int i = 0; i < options.num_pattern_points; ++i) {
    pattern.emplace_back(sector * unit(rng), options.wall_half_height * (2 * unit(rng) - 1));
  }
  for (int c = 0; c < options.num_copies; ++c) {
    for (const Eigen::Vector2d& p : pattern) {
      const double angle = c * sector + p.x();
      scene.points.emplace_back(options.wall_radius * std::cos(angle),
                                options.wall_radius * std::sin(angle), p.y());
    }
  }
  const FeatureDescriptors pattern_descriptors =
      RandomDescriptors(options.num_pattern_points, &rng);

  scene.reference.AddCamera(scene.camera);
  image_t next_id = 1;
  const int n = options.num_reference_per_pass;
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < n; ++i) {
      const double deg = 360.0 * i / n + pass * 1.5;
      const Rigid3d pose = RingCameraPose(deg, options.camera_radius, pass == 0 ? 6.0 : -6.0,
                                          pass == 0 ? 8.0 : -8.0);
      Image image;
      image.image_id = next_id++;
      image.name = StrCat("db", pass + 1, "/", 1000 + i, ".png");
      image.camera_id = 1;
      image.cam_from_world = pose;
      internal::ObserveRing(&scene, image.image_id, pose, pattern_descriptors, &rng);
      for (Eigen::Index k = 0; k < scene.keypoints[image.image_id].xy.rows(); ++k) {
        Point2D point2D;
        point2D.xy = scene.keypoints[image.image_id].xy.row(k).cast<double>().transpose();
        image.points2D.push_back(point2D);
      }
      scene.truth[image.name] = pose;
      scene.reference_ids.push_back(image.image_id);
      scene.reference.AddImage(image);
    }
  }
  std::map<int, std::vector<TrackElement>> tracks;
  for (const image_t image_id : scene.reference_ids) {
    const std::vector<int>& ids = scene.keypoint_point[image_id];
    for (size_t k = 0; k < ids.size(); ++k) {
      if (ids[k] >= 0) tracks[ids[k]].push_back({image_id, static_cast<point2D_t>(k)});
    }
  }
  std::bernoulli_distribution reconstructed(options.reference_point_ratio);
  for (const auto& [point, track] : tracks) {
    if (track.size() < 2 || !reconstructed(rng)) continue;
    const point3D_t id = scene.reference.AddPoint3D(scene.points[point], track);
    scene.reference.GetPoint3D(id).error = 0.3;
  }
  for (int i = 0; i < options.num_query; ++i) {
    const int num_dashed =
        options.dash_begin < 0
            ? 0
            : std::clamp(i + 1, options.dash_begin, options.dash_end) - options.dash_begin;
    const double deg = options.query_start_deg + options.query_step_deg * (i - num_dashed) +
                       options.dash_step_deg * num_dashed;
    const double turn =
        options.turn_begin >= 0 && i >= options.turn_begin ? options.turn_yaw_deg : 0.0;
    const Rigid3d pose = RingCameraPose(deg, options.camera_radius, 2.0 * std::sin(0.1 * i),
                                        3.0 * std::sin(0.05 * i) + turn);
    const image_t image_id = next_id++;
    const std::string name = StrCat("query/", 2000 + i, ".png");
    const bool blank = i >= options.blank_begin && i < options.blank_end;
    internal::ObserveRing(&scene, image_id, pose, pattern_descriptors, &rng, blank);
    scene.truth[name] = pose;
    scene.query_ids.push_back(image_id);
    scene.query_names.push_back(name);
  }
  return scene;
}

}  // namespace anchorloc::test

#include "sfm/ring_scene_database.h"
