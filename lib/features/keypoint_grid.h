// A uniform grid (bucket) index over 2D keypoints for radius queries, as used
// by the projection-guided matcher.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "util/types.h"

namespace anchorloc {

// Buckets keypoints into square cells so that the keypoints near a location
// are found by visiting the few cells the query disk overlaps.
class KeypointGrid {
 public:
  // Indexes `points` (pixels) with cells of `cell_size` pixels (> 0, best
  // about the query radius). Non-finite points are never returned.
  KeypointGrid(const std::vector<Eigen::Vector2d>& points, double cell_size);

  // Appends to `indices` the points at distance <= radius from `center`,
  // grouped by cell (not in index order).
  void FindWithinRadius(const Eigen::Vector2d& center, double radius,
                        std::vector<point2D_t>* indices) const;

  size_t NumPoints() const { return num_points_; }
  double CellSize() const { return cell_size_; }

 private:
  size_t num_points_ = 0;
  double cell_size_ = 1.0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // corner of cell (0, 0)
  int num_cells_x_ = 0;
  int num_cells_y_ = 0;
  // Points of cell c are sorted_*[cell_begin_[c], cell_begin_[c + 1]).
  std::vector<uint32_t> cell_begin_;
  std::vector<point2D_t> sorted_indices_;
  std::vector<Eigen::Vector2d> sorted_points_;
};

}  // namespace anchorloc
