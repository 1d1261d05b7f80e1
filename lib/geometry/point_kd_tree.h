// A kd-tree (nanoflann, Debian's libnanoflann-dev) over 3D points held in a
// vector elsewhere: nearest neighbours and radius searches by position.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <nanoflann.hpp>

namespace anchorloc {

// nanoflann's dataset concept over a vector of points (not owned; it must
// outlive the tree).
struct PointCloudAdaptor {
  const std::vector<Eigen::Vector3d>* points = nullptr;
  size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(size_t index, size_t dim) const { return (*points)[index](dim); }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox&) const {
    return false;
  }
};

// Squared Euclidean distances; indices into the vector.
using PointKdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>,
                                        PointCloudAdaptor, 3, size_t>;

}  // namespace anchorloc
