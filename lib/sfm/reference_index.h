// Spatial candidates: the reference cameras nearest a (predicted) pose by
// projection centre, filtered by viewing direction. A k-d tree over the
// centres (nanoflann) keeps each query logarithmic in the model size.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "scene/reconstruction.h"
#include "util/types.h"

namespace anchorloc {

// A reference image near a query pose.
struct SpatialNeighbor {
  image_t image_id = kInvalidImageId;
  double distance = 0.0;   // between projection centres, model units
  double angle_deg = 0.0;  // between the optical axes
};

// k-d tree over the projection centres of a fixed set of images.
class ReferenceCameraIndex {
 public:
  // Indexes the given images of `reconstruction` (their poses are copied).
  ReferenceCameraIndex(const Reconstruction& reconstruction, const std::vector<image_t>& image_ids);
  ~ReferenceCameraIndex();
  ReferenceCameraIndex(const ReferenceCameraIndex&) = delete;
  ReferenceCameraIndex& operator=(const ReferenceCameraIndex&) = delete;

  // Up to `num_neighbors` images whose optical axis is within max_angle_deg
  // of the pose's, nearest centre first. Among the `num_searched` nearest
  // centres (at least num_neighbors) only those passing the angle test count.
  std::vector<SpatialNeighbor> Nearest(const Rigid3d& cam_from_world, size_t num_neighbors,
                                       double max_angle_deg, size_t num_searched) const;

  size_t NumImages() const { return image_ids_.size(); }

 private:
  struct Tree;
  std::vector<image_t> image_ids_;
  std::vector<Eigen::Vector3d> centers_;
  std::vector<Eigen::Vector3d> axes_;  // optical axes (camera z) in world
  std::unique_ptr<Tree> tree_;
};

// The optical axis (camera +z) of a cam_from_world pose in world coordinates.
Eigen::Vector3d ViewingDirection(const Rigid3d& cam_from_world);

}  // namespace anchorloc
