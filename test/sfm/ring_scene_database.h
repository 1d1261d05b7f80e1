// The database of a RingScene (test/sfm/ring_scene.h): one camera, every
// image with its keypoints and descriptors, and verified matches as stock
// colmap's sequential matcher (query frames up to 25 apart) and vocabulary
// tree matcher (each query frame with a few true reference neighbours and
// with reference images one or two pattern copies away) would leave them.
#pragma once

#include <algorithm>
#include <filesystem>
#include <unordered_map>

#include "scene/database.h"

namespace anchorloc::test {

// Matches between two images of the scene: keypoints that see the same point
// (by_pattern false) or the same pattern point of any copy (by_pattern true,
// skipping pattern points an image sees twice).
inline FeatureMatches RingMatches(const RingScene& scene, image_t image_id1, image_t image_id2,
                                  bool by_pattern) {
  const int num_pattern = scene.options.num_pattern_points;
  auto index = [&](image_t image_id) {
    std::unordered_map<int, int> first;  // key -> keypoint, -1 if repeated
    const std::vector<int>& ids = scene.keypoint_point.at(image_id);
    for (size_t k = 0; k < ids.size(); ++k) {
      if (ids[k] < 0) continue;
      const int key = by_pattern ? ids[k] % num_pattern : ids[k];
      const auto [it, inserted] = first.emplace(key, static_cast<int>(k));
      if (!inserted) it->second = -1;
    }
    return first;
  };
  const auto index1 = index(image_id1);
  const auto index2 = index(image_id2);
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [key, k1] : index1) {
    const auto it = index2.find(key);
    if (k1 < 0 || it == index2.end() || it->second < 0) continue;
    pairs.emplace_back(k1, it->second);
  }
  std::sort(pairs.begin(), pairs.end());
  FeatureMatches matches(static_cast<Eigen::Index>(pairs.size()), 2);
  for (size_t i = 0; i < pairs.size(); ++i) {
    matches(static_cast<Eigen::Index>(i), 0) = pairs[i].first;
    matches(static_cast<Eigen::Index>(i), 1) = pairs[i].second;
  }
  return matches;
}

// The reference images whose centres are nearest to a pose's centre.
inline std::vector<image_t> NearestReferenceImages(const RingScene& scene, const Rigid3d& pose,
                                                   int num) {
  std::vector<std::pair<double, image_t>> by_distance;
  for (const image_t image_id : scene.reference_ids) {
    const Rigid3d& other = scene.reference.GetImage(image_id).cam_from_world;
    by_distance.emplace_back((ProjectionCenter(other) - ProjectionCenter(pose)).norm(), image_id);
  }
  std::sort(by_distance.begin(), by_distance.end());
  std::vector<image_t> nearest;
  for (int i = 0; i < num && i < static_cast<int>(by_distance.size()); ++i) {
    nearest.push_back(by_distance[i].second);
  }
  return nearest;
}

// Writes the scene's database to `path` (which must not exist).
inline void WriteRingDatabase(const RingScene& scene, const std::filesystem::path& path) {
  Database database = Database::Open(path, Database::Mode::kReadWrite);
  DatabaseTransaction transaction(&database);
  database.WriteCamera(scene.camera, /*use_camera_id=*/true);
  auto write_image = [&](image_t image_id, const std::string& name) {
    DatabaseImage image;
    image.image_id = image_id;
    image.name = name;
    image.camera_id = scene.camera.camera_id;
    database.WriteImage(image, /*use_image_id=*/true);
    database.WriteKeypoints(image_id, scene.keypoints.at(image_id));
    database.WriteDescriptors(image_id, scene.descriptors.at(image_id));
  };
  for (const image_t image_id : scene.reference_ids) {
    write_image(image_id, scene.reference.GetImage(image_id).name);
  }
  for (size_t i = 0; i < scene.query_ids.size(); ++i) {
    write_image(scene.query_ids[i], scene.query_names[i]);
  }
  auto write_pair = [&](image_t image_id1, image_t image_id2, bool by_pattern,
                        int max_matches = -1) {
    if (database.ExistsTwoViewGeometry(image_id1, image_id2)) return;
    TwoViewGeometry geometry;
    geometry.config = TwoViewGeometryConfig::kCalibrated;
    geometry.inlier_matches = RingMatches(scene, image_id1, image_id2, by_pattern);
    if (max_matches >= 0 && geometry.inlier_matches.rows() > max_matches) {
      // Every k-th match, so that the few left still cover the image.
      const FeatureMatches all = geometry.inlier_matches;
      geometry.inlier_matches.resize(max_matches, 2);
      for (int r = 0; r < max_matches; ++r) {
        geometry.inlier_matches.row(r) = all.row(r * all.rows() / max_matches);
      }
    }
    if (geometry.inlier_matches.rows() < 15) return;
    database.WriteMatches(image_id1, image_id2, geometry.inlier_matches);
    database.WriteTwoViewGeometry(image_id1, image_id2, geometry);
  };
  const size_t num_query = scene.query_ids.size();
  const size_t isolated = static_cast<size_t>(scene.options.isolated_query);
  const auto weak = [&](size_t i) {
    return static_cast<int>(i) >= scene.options.weak_begin &&
           static_cast<int>(i) < scene.options.weak_end;
  };
  for (size_t i = 0; i < num_query; ++i) {
    for (size_t j = i + 1; j < std::min(num_query, i + 26); ++j) {
      if (j == isolated) continue;  // isolated: pairs with later frames only
      if (weak(i) != weak(j) || (weak(i) && j > i + 2)) continue;
      write_pair(scene.query_ids[i], scene.query_ids[j], /*by_pattern=*/false);
    }
    if (i == isolated) continue;
    if (weak(i) && scene.options.weak_unmatched_begin >= 0 &&
        static_cast<int>(i) >= scene.options.weak_unmatched_begin) {
      continue;
    }
    const Rigid3d& pose = scene.truth.at(scene.query_names[i]);
    const int max_matches = weak(i) ? scene.options.weak_max_matches : -1;
    for (const image_t ref : NearestReferenceImages(
             scene, pose,
             weak(i) ? scene.options.weak_num_true_partners : scene.options.num_true_retrieval)) {
      write_pair(scene.query_ids[i], ref, /*by_pattern=*/true, max_matches);
    }
    const double copy_deg = 360.0 / scene.options.num_copies;
    const double offsets[] = {copy_deg, -copy_deg, 2 * copy_deg};
    const int num_wrong =
        weak(i) ? scene.options.weak_num_wrong_partners : scene.options.num_wrong_retrieval;
    for (int k = 0; k < num_wrong; ++k) {
      const Rigid3d moved = pose * RingRotation(offsets[k % 3]).Inverse();
      const std::vector<image_t> near = NearestReferenceImages(scene, moved, 1 + k / 3);
      write_pair(scene.query_ids[i], near.back(), /*by_pattern=*/true, max_matches);
    }
  }
  transaction.Commit();
}

}  // namespace anchorloc::test
