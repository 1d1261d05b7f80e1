#include "sfm/registration_common.h"

#include <algorithm>

#include <glog/logging.h>

#include "util/error.h"

namespace anchorloc {

void ConformModelToDatabase(const Database& database, const std::string& model_source,
                            Reconstruction* model) {
  std::unordered_map<image_t, DatabaseImage> by_id;
  for (DatabaseImage& image : database.ReadAllImages()) by_id.emplace(image.image_id, image);
  size_t num_completed = 0;
  for (const image_t image_id : model->ImageIds()) {
    Image& image = model->GetImage(image_id);
    const auto it = by_id.find(image_id);
    if (it == by_id.end()) {
      ThrowError(model_source, ": image ", image_id, " (", image.name, ") is not in ",
                 database.path().string(), "; was the model built from this database?");
    }
    if (it->second.name != image.name) {
      ThrowError(model_source, ": image ", image_id, " is named '", image.name, "' but ",
                 database.path().string(), " names image ", image_id, " '", it->second.name,
                 "'; was the model built from this database?");
    }
    const size_t num_keypoints = database.NumKeypoints(image_id);
    if (image.points2D.empty() && num_keypoints > 0) {
      // colmap point_triangulator writes an image without correspondences
      // with no points2D: it observes nothing, so its keypoints join unlinked.
      const FeatureKeypoints keypoints = database.ReadKeypoints(image_id);
      image.points2D.resize(keypoints.size());
      for (size_t i = 0; i < keypoints.size(); ++i) {
        image.points2D[i].xy =
            keypoints.xy.row(static_cast<Eigen::Index>(i)).transpose().cast<double>();
      }
      ++num_completed;
      continue;
    }
    if (num_keypoints != image.points2D.size()) {
      ThrowError(model_source, ": image ", image_id, " (", image.name, ") has ",
                 image.points2D.size(), " points2D but ", database.path().string(), " has ",
                 num_keypoints, " keypoints for it; was the model built from this database?");
    }
  }
  if (num_completed > 0) {
    LOG(INFO) << model_source << ": " << num_completed
              << " image(s) had no points2D (no observations, as colmap point_triangulator "
                 "writes them); their database keypoints were added unlinked";
  }
}

std::unordered_map<std::string, DatabaseImage> DatabaseImagesByName(const Database& database) {
  std::unordered_map<std::string, DatabaseImage> by_name;
  for (DatabaseImage& image : database.ReadAllImages()) {
    std::string name = image.name;
    by_name.emplace(std::move(name), std::move(image));
  }
  return by_name;
}

bool AddCameraIfMissing(const Database& database, camera_t camera_id,
                        Reconstruction* reconstruction,
                        const std::vector<image_t>* reference_image_ids) {
  if (reconstruction->ExistsCamera(camera_id)) return false;
  Camera camera = database.ReadCamera(camera_id);
  if (reference_image_ids == nullptr) {
    reconstruction->AddCamera(camera);
    return false;
  }
  std::unordered_map<camera_t, size_t> num_images;
  for (const image_t image_id : *reference_image_ids) {
    ++num_images[reconstruction->GetImage(image_id).camera_id];
  }
  camera_t best = kInvalidCameraId;
  for (const auto& [reference_camera_id, count] : num_images) {
    const Camera& reference = reconstruction->GetCamera(reference_camera_id);
    if (reference.model_id != camera.model_id || reference.width != camera.width ||
        reference.height != camera.height) {
      continue;
    }
    if (best == kInvalidCameraId || count > num_images[best] ||
        (count == num_images[best] && reference_camera_id < best)) {
      best = reference_camera_id;
    }
  }
  const bool from_reference = best != kInvalidCameraId;
  if (from_reference) camera.params = reconstruction->GetCamera(best).params;
  LOG(INFO) << "camera " << camera_id << ": "
            << (from_reference ? StrCat("intrinsics of reference camera ", best)
                               : std::string("no reference camera of its model and size; "
                                             "intrinsics from the database"));
  reconstruction->AddCamera(camera);
  return from_reference;
}

void AddRegisteredImage(const DatabaseImage& database_image, const KeypointPositionList& keypoints,
                        const Rigid3d& cam_from_world, Reconstruction* reconstruction) {
  Image image;
  image.image_id = database_image.image_id;
  image.name = database_image.name;
  image.camera_id = database_image.camera_id;
  image.cam_from_world = cam_from_world;
  image.points2D.resize(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) image.points2D[i].xy = keypoints[i];
  reconstruction->AddImage(std::move(image));
}

size_t UnlinkImage(Reconstruction* reconstruction, const image_t image_id,
                   const std::function<bool(point3D_t)>& keep) {
  Image& image = reconstruction->GetImage(image_id);
  std::vector<point3D_t> unlinked;
  for (point2D_t idx = 0; idx < image.points2D.size(); ++idx) {
    if (!image.points2D[idx].HasPoint3D()) continue;
    unlinked.push_back(image.points2D[idx].point3D_id);
    reconstruction->DeleteObservation(image_id, idx);
  }
  size_t num_deleted = 0;
  for (const point3D_t point3D_id : unlinked) {
    if (!reconstruction->ExistsPoint3D(point3D_id) || keep(point3D_id)) continue;
    if (reconstruction->GetPoint3D(point3D_id).track.size() < 2) {
      reconstruction->DeletePoint3D(point3D_id);
      ++num_deleted;
    }
  }
  return num_deleted;
}

point3D_t MaxPoint3DId(const Reconstruction& reconstruction) {
  point3D_t max_id = 0;
  for (const point3D_t id : reconstruction.Point3DIds()) max_id = std::max(max_id, id);
  return max_id;
}

}  // namespace anchorloc
