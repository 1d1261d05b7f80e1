// Sub-pixel location of a dark blob in a rendered image (for marker tests).
#pragma once

#include <algorithm>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "image/bitmap.h"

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

// Centroid of the pixels darker than the mid level between the darkest and
// the brightest pixel within `radius` px of `guess`, weighted by how much
// darker: a bright surround contributes nothing even when the light or the
// vignetting shades it unevenly (which biases DarkCentroid towards the darker
// side). Returns `guess` if the window is uniform.
inline Eigen::Vector2d DarkCentroidBelowMidLevel(const Bitmap& bitmap, const Eigen::Vector2d& guess,
                                                 double radius) {
  double darkest = 255.0, brightest = 0.0;
  for (int row = 0; row < bitmap.height; ++row) {
    for (int column = 0; column < bitmap.width; ++column) {
      if ((Eigen::Vector2d(column + 0.5, row + 0.5) - guess).norm() > radius) continue;
      darkest = std::min(darkest, static_cast<double>(bitmap.At(column, row)));
      brightest = std::max(brightest, static_cast<double>(bitmap.At(column, row)));
    }
  }
  const double mid = 0.5 * (darkest + brightest);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight_sum = 0.0;
  for (int row = 0; row < bitmap.height; ++row) {
    for (int column = 0; column < bitmap.width; ++column) {
      const Eigen::Vector2d center(column + 0.5, row + 0.5);
      if ((center - guess).norm() > radius) continue;
      const double weight = std::max(0.0, mid - bitmap.At(column, row));
      sum += weight * center;
      weight_sum += weight;
    }
  }
  return weight_sum > 0.0 ? Eigen::Vector2d(sum / weight_sum) : guess;
}

}  // namespace anchorloc::test
