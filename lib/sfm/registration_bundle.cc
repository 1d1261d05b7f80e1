#include "sfm/registration_bundle.h"

#include <cmath>
#include <memory>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include "estimators/triangulation.h"
#include "sfm/frame_triangulation.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool RegistrationBundleOptions::Check() const {
  CHECK_OPTION_NESTED(solver);
  CHECK_OPTION_GT(max_reproj_error_px, 0);
  CHECK_OPTION_GE(keypoint_sigma_floor, 0.0);
  return true;
}

namespace {

// sqrt((floor^2 + s^2) / (floor^2 + 1)) for each observation's relative
// keypoint scale s; each image's scales are read once for the solve.
BundleAdjustmentConfig::ObservationSigma KeypointScaleSigma(FeatureCache* features, double floor) {
  auto scales =
      std::make_shared<std::unordered_map<image_t, std::shared_ptr<const std::vector<double>>>>();
  const double floor_squared = floor * floor;
  return [features, scales, floor_squared](image_t image_id, point2D_t point2D_idx) {
    auto it = scales->find(image_id);
    if (it == scales->end()) {
      it = scales->emplace(image_id, features->RelativeKeypointScales(image_id)).first;
    }
    if (point2D_idx >= it->second->size()) {
      ThrowError("bundle adjustment: observation ", point2D_idx, " of image ", image_id,
                 " lies beyond its ", it->second->size(), " keypoints in the database");
    }
    const double scale = (*it->second)[point2D_idx];
    return std::sqrt((floor_squared + scale * scale) / (floor_squared + 1.0));
  };
}

}  // namespace

RegistrationBundleSummary AdjustRegisteredFrames(
    Reconstruction* reconstruction, const std::vector<image_t>& image_ids,
    const std::function<bool(point3D_t)>& is_frozen_point, const RegistrationBundleOptions& options,
    const std::vector<camera_t>& variable_cameras, FeatureCache* features) {
  ThrowIfInvalid(options, "RegistrationBundleOptions");
  RegistrationBundleSummary summary;
  BundleAdjustmentConfig config;
  if (options.weight_by_keypoint_scale && features != nullptr) {
    config.SetObservationSigma(KeypointScaleSigma(features, options.keypoint_sigma_floor));
  }
  for (const camera_t camera_id : variable_cameras) config.SetVariableIntrinsics(camera_id);
  for (const image_t image_id : image_ids) {
    const Image& image = reconstruction->GetImage(image_id);
    config.AddImage(image_id);
    for (const Point2D& point2D : image.points2D) {
      if (!point2D.HasPoint3D()) continue;
      // Explicit status for every point: a frozen point whose observations
      // all lie in adjusted frames would otherwise be made variable.
      if (is_frozen_point(point2D.point3D_id)) {
        config.SetConstantPoint(point2D.point3D_id);
      } else {
        config.AddVariablePoint(point2D.point3D_id);
      }
    }
  }
  summary.solve = BundleAdjust(options.solver, config, reconstruction);
  // Refresh the stored error of the free points.
  for (const point3D_t point3D_id : config.VariablePoints()) {
    if (!reconstruction->ExistsPoint3D(point3D_id)) continue;
    Point3D& point3D = reconstruction->GetPoint3D(point3D_id);
    point3D.error = MeanReprojectionError(*reconstruction, point3D);
  }
  std::tie(summary.num_filtered_observations, summary.num_deleted_points) =
      FilterObservations(reconstruction, image_ids, is_frozen_point, options.max_reproj_error_px);
  return summary;
}

std::pair<size_t, size_t> FilterObservations(Reconstruction* reconstruction,
                                             const std::vector<image_t>& image_ids,
                                             const std::function<bool(point3D_t)>& is_frozen_point,
                                             double max_error_px) {
  size_t num_filtered = 0;
  std::unordered_set<point3D_t> touched;
  for (const image_t image_id : image_ids) {
    Image& image = reconstruction->GetImage(image_id);
    const Camera& camera = reconstruction->GetCamera(image.camera_id);
    for (point2D_t idx = 0; idx < image.points2D.size(); ++idx) {
      const point3D_t point3D_id = image.points2D[idx].point3D_id;
      if (point3D_id == kInvalidPoint3DId) continue;
      const double error =
          CalculateReprojectionError(image.cam_from_world, camera, image.points2D[idx].xy,
                                     reconstruction->GetPoint3D(point3D_id).xyz);
      if (error <= max_error_px) continue;
      reconstruction->DeleteObservation(image_id, idx);
      touched.insert(point3D_id);
      ++num_filtered;
    }
  }
  size_t num_deleted = 0;
  for (const point3D_t point3D_id : touched) {
    if (is_frozen_point(point3D_id)) continue;
    if (reconstruction->GetPoint3D(point3D_id).track.size() >= 2) continue;
    reconstruction->DeletePoint3D(point3D_id);
    ++num_deleted;
  }
  return {num_filtered, num_deleted};
}

}  // namespace anchorloc
