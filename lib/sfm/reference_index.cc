#include "sfm/reference_index.h"

#include <algorithm>
#include <cmath>

#include "geometry/point_kd_tree.h"

namespace anchorloc {

struct ReferenceCameraIndex::Tree {
  PointCloudAdaptor cloud;
  std::unique_ptr<PointKdTree> tree;
};

Eigen::Vector3d ViewingDirection(const Rigid3d& cam_from_world) {
  return cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
}

ReferenceCameraIndex::ReferenceCameraIndex(const Reconstruction& reconstruction,
                                           const std::vector<image_t>& image_ids)
    : image_ids_(image_ids), tree_(std::make_unique<Tree>()) {
  centers_.reserve(image_ids_.size());
  axes_.reserve(image_ids_.size());
  for (const image_t image_id : image_ids_) {
    const Rigid3d& cam_from_world = reconstruction.GetImage(image_id).cam_from_world;
    centers_.push_back(ProjectionCenter(cam_from_world));
    axes_.push_back(ViewingDirection(cam_from_world));
  }
  tree_->cloud.points = &centers_;
  tree_->tree =
      std::make_unique<PointKdTree>(3, tree_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

ReferenceCameraIndex::~ReferenceCameraIndex() = default;

std::vector<SpatialNeighbor> ReferenceCameraIndex::Nearest(const Rigid3d& cam_from_world,
                                                           size_t num_neighbors,
                                                           double max_angle_deg,
                                                           size_t num_searched) const {
  std::vector<SpatialNeighbor> neighbors;
  if (image_ids_.empty() || num_neighbors == 0) return neighbors;
  const size_t num_query = std::min(image_ids_.size(), std::max(num_neighbors, num_searched));
  const Eigen::Vector3d center = ProjectionCenter(cam_from_world);
  const Eigen::Vector3d axis = ViewingDirection(cam_from_world);
  std::vector<size_t> indices(num_query);
  std::vector<double> squared_distances(num_query);
  const size_t num_found =
      tree_->tree->knnSearch(center.data(), num_query, indices.data(), squared_distances.data());
  const double min_cos = std::cos(max_angle_deg * M_PI / 180.0);
  for (size_t i = 0; i < num_found && neighbors.size() < num_neighbors; ++i) {
    const double cos_angle = std::clamp(axes_[indices[i]].dot(axis), -1.0, 1.0);
    if (cos_angle < min_cos) continue;
    neighbors.push_back({image_ids_[indices[i]], std::sqrt(squared_distances[i]),
                         std::acos(cos_angle) * 180.0 / M_PI});
  }
  return neighbors;
}

}  // namespace anchorloc
