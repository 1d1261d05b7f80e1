#include "features/keypoint_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/error.h"

namespace anchorloc {
namespace {

// Caps the number of cells (at this many per point, or kMinMaxCells), so a
// stray far-away keypoint cannot make the grid huge; the cells grow instead.
constexpr double kMaxCellsPerPoint = 16.0;
constexpr double kMinMaxCells = 4096.0;

}  // namespace

KeypointGrid::KeypointGrid(const std::vector<Eigen::Vector2d>& points, double cell_size)
    : num_points_(points.size()), cell_size_(cell_size) {
  if (!(cell_size > 0.0) || !std::isfinite(cell_size)) {
    ThrowError("KeypointGrid: cell size ", cell_size, " is not a positive number");
  }
  Eigen::Vector2d min_corner = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector2d max_corner = -min_corner;
  bool any_finite = false;
  for (const Eigen::Vector2d& point : points) {
    if (point.allFinite()) {
      min_corner = min_corner.cwiseMin(point);
      max_corner = max_corner.cwiseMax(point);
      any_finite = true;
    }
  }
  if (!any_finite) {
    cell_begin_.assign(1, 0);
    return;
  }
  const Eigen::Vector2d extent = max_corner - min_corner;
  const double max_cells = std::max(kMinMaxCells, kMaxCellsPerPoint * points.size());
  while ((extent.x() / cell_size_ + 1.0) * (extent.y() / cell_size_ + 1.0) > max_cells) {
    cell_size_ *= 1.5;
  }
  origin_ = min_corner;
  num_cells_x_ = static_cast<int>(extent.x() / cell_size_) + 1;
  num_cells_y_ = static_cast<int>(extent.y() / cell_size_) + 1;

  // Counting sort by cell keeps each cell's points in increasing index.
  std::vector<int> point_cell(points.size(), -1);
  cell_begin_.assign(static_cast<size_t>(num_cells_x_) * num_cells_y_ + 1, 0);
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      continue;
    }
    const Eigen::Vector2d offset = (points[i] - origin_) / cell_size_;
    const int cx = std::min(num_cells_x_ - 1, static_cast<int>(offset.x()));
    const int cy = std::min(num_cells_y_ - 1, static_cast<int>(offset.y()));
    point_cell[i] = cy * num_cells_x_ + cx;
    ++cell_begin_[point_cell[i] + 1];
  }
  for (size_t c = 1; c < cell_begin_.size(); ++c) {
    cell_begin_[c] += cell_begin_[c - 1];
  }
  sorted_indices_.resize(cell_begin_.back());
  sorted_points_.resize(cell_begin_.back());
  std::vector<uint32_t> next(cell_begin_.begin(), cell_begin_.end() - 1);
  for (size_t i = 0; i < points.size(); ++i) {
    if (point_cell[i] >= 0) {
      const uint32_t slot = next[point_cell[i]]++;
      sorted_indices_[slot] = static_cast<point2D_t>(i);
      sorted_points_[slot] = points[i];
    }
  }
}

void KeypointGrid::FindWithinRadius(const Eigen::Vector2d& center, double radius,
                                    std::vector<point2D_t>* indices) const {
  if (num_cells_x_ == 0 || !center.allFinite() || !(radius >= 0.0)) {
    return;
  }
  const Eigen::Vector2d low = (center - origin_).array() - radius;
  const Eigen::Vector2d high = (center - origin_).array() + radius;
  if (high.x() < 0.0 || high.y() < 0.0) {
    return;
  }
  const double max_x = num_cells_x_ * cell_size_;
  const double max_y = num_cells_y_ * cell_size_;
  if (low.x() >= max_x || low.y() >= max_y) {
    return;
  }
  const int x_begin = std::max(0, static_cast<int>(std::floor(low.x() / cell_size_)));
  const int y_begin = std::max(0, static_cast<int>(std::floor(low.y() / cell_size_)));
  const int x_end = std::min(num_cells_x_ - 1, static_cast<int>(high.x() / cell_size_));
  const int y_end = std::min(num_cells_y_ - 1, static_cast<int>(high.y() / cell_size_));
  const double squared_radius = radius * radius;
  for (int y = y_begin; y <= y_end; ++y) {
    for (int x = x_begin; x <= x_end; ++x) {
      const int cell = y * num_cells_x_ + x;
      for (uint32_t slot = cell_begin_[cell]; slot < cell_begin_[cell + 1]; ++slot) {
        if ((sorted_points_[slot] - center).squaredNorm() <= squared_radius) {
          indices->push_back(sorted_indices_[slot]);
        }
      }
    }
  }
}

}  // namespace anchorloc
