// Checks and helpers shared by anchor and sequential registration: the model
// must belong to the database, frames enter the model as images whose
// points2D are their database keypoints.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/feature_cache.h"

namespace anchorloc {

// Throws anchorloc::Error naming `model_source` and the image unless every
// image of the model exists in the database under the same id and name and
// has as many points2D as the database has keypoints (a model of another
// database otherwise; COLMAP's mapper keeps database ids and keypoints). An
// image with no points2D at all observes nothing (colmap point_triangulator
// writes images without correspondences so): it gets its database keypoints,
// unlinked.
void ConformModelToDatabase(const Database& database, const std::string& model_source,
                            Reconstruction* model);

// Database images by name (one query).
std::unordered_map<std::string, DatabaseImage> DatabaseImagesByName(const Database& database);

// Adds the database's camera `camera_id` to the model unless it has it (the
// model's refined intrinsics win). With `reference_image_ids` given, a new
// camera takes the parameters of the reference camera of the same model and
// image size that most of those images use: the same device filmed the
// reference and the query (one camera per pass folder in the database), and
// the database holds only colmap's initial guess (focal = 1.2 x max side).
// Returns true if the parameters came from a reference camera.
bool AddCameraIfMissing(const Database& database, camera_t camera_id,
                        Reconstruction* reconstruction,
                        const std::vector<image_t>* reference_image_ids = nullptr);

// Adds a registered image: database id, name and camera, the pose, and one
// point2D (without a 3D point) per keypoint.
void AddRegisteredImage(const DatabaseImage& database_image, const KeypointPositionList& keypoints,
                        const Rigid3d& cam_from_world, Reconstruction* reconstruction);

// Deletes every observation of an image (it stays, with no point2D linked)
// and then the points left with fewer than two observations, except those
// `keep` is true for. Returns the number of points deleted.
size_t UnlinkImage(Reconstruction* reconstruction, image_t image_id,
                   const std::function<bool(point3D_t)>& keep);

// Largest point3D id of a model (0 if none): points created later get larger
// ids, so `id <= this` tells the input points apart.
point3D_t MaxPoint3DId(const Reconstruction& reconstruction);

}  // namespace anchorloc
