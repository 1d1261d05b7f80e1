#include "sfm/drift_correction.h"

#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "util/error.h"

namespace anchorloc {

Rigid3d PartialCorrection(const Rigid3d& corrected_from_world, const Eigen::Vector3d& pivot,
                          double fraction) {
  const Eigen::Quaterniond rotation =
      Eigen::Quaterniond::Identity().slerp(fraction, corrected_from_world.rotation).normalized();
  const Eigen::Vector3d pivot_shift = corrected_from_world * pivot - pivot;
  return Rigid3d(rotation, pivot + fraction * pivot_shift - rotation * pivot);
}

DriftCorrection SpreadDriftCorrection(image_t start, const std::vector<image_t>& segment,
                                      const Rigid3d& tracked_cam_from_world,
                                      const Rigid3d& reacquired_cam_from_world,
                                      point3D_t max_frozen_point3D_id, Reconstruction* model) {
  DriftCorrection result;
  const Rigid3d corrected_from_world = reacquired_cam_from_world.Inverse() * tracked_cam_from_world;
  const Eigen::Vector3d pivot = ProjectionCenter(tracked_cam_from_world);
  result.shift = (ProjectionCenter(reacquired_cam_from_world) - pivot).norm();
  result.rotation_deg =
      corrected_from_world.rotation.angularDistance(Eigen::Quaterniond::Identity()) * 180.0 / M_PI;
  if (segment.empty()) return result;
  for (const image_t image_id : segment) {
    if (!model->ExistsImage(image_id)) ThrowError("drift correction: no image ", image_id);
  }
  if (!model->ExistsImage(start)) ThrowError("drift correction: no start image ", start);

  // Each image's path from the start, over the path on to the tracked centre.
  std::unordered_map<image_t, double> share_of_image;
  Eigen::Vector3d previous = ProjectionCenter(model->GetImage(start).cam_from_world);
  double length = 0.0;
  for (const image_t image_id : segment) {
    const Eigen::Vector3d center = ProjectionCenter(model->GetImage(image_id).cam_from_world);
    length += (center - previous).norm();
    share_of_image[image_id] = length;
    previous = center;
  }
  length += (pivot - previous).norm();
  if (!(length > 0.0)) return result;
  for (auto& [image_id, share] : share_of_image) share /= length;

  // The points first, from their observers' shares; then the poses.
  std::unordered_set<point3D_t> seen;
  for (const image_t image_id : segment) {
    for (const Point2D& point2D : model->GetImage(image_id).points2D) {
      if (!point2D.HasPoint3D() || point2D.point3D_id <= max_frozen_point3D_id) continue;
      if (!seen.insert(point2D.point3D_id).second) continue;
      Point3D& point = model->GetPoint3D(point2D.point3D_id);
      double share = 0.0;
      for (const TrackElement& element : point.track) {
        const auto it = share_of_image.find(element.image_id);
        if (it != share_of_image.end()) share += it->second;
      }
      share /= static_cast<double>(point.track.size());
      point.xyz = PartialCorrection(corrected_from_world, pivot, share) * point.xyz;
      ++result.num_points;
    }
  }
  for (const image_t image_id : segment) {
    Image& image = model->GetImage(image_id);
    image.cam_from_world =
        image.cam_from_world *
        PartialCorrection(corrected_from_world, pivot, share_of_image.at(image_id)).Inverse();
    ++result.num_images;
  }
  return result;
}

}  // namespace anchorloc
