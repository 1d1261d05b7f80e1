// Sub-pixel location of a dark blob in a rendered image (for marker tests).
#pragma once

#include <algorithm>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "synthetic/bitmap.h"

namespace anchorloc::test {

// Intensity-weighted centroid of a dark blob: weights are the darkness below
// the brightest pixel within `radius` px of `guess`; pixel (c, r) sits at its
// centre (c + 0.5, r + 0.5). Returns `guess` if the window is uniform.
inline Eigen::Vector2d DarkCentroid(const Bitmap& bitmap, const Eigen::Vector2d& guess,
                                    double radius) {
  std::vector<std::pair<Eigen::Vector2d, double>> samples;
  double brightest = 0.0;
  for (int row = 0; row < bitmap.height; ++row) {
    for (int column = 0; column < bitmap.width; ++column) {
      const Eigen::Vector2d center(column + 0.5, row + 0.5);
      if ((center - guess).norm() > radius) continue;
      brightest = std::max(brightest, static_cast<double>(bitmap.At(column, row)));
      samples.emplace_back(center, bitmap.At(column, row));
    }
  }
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight_sum = 0.0;
  for (const auto& [center, value] : samples) {
    sum += (brightest - value) * center;
    weight_sum += brightest - value;
  }
  return weight_sum > 0.0 ? Eigen::Vector2d(sum / weight_sum) : guess;
}

}  // namespace anchorloc::test
