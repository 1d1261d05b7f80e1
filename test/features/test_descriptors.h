// Random SIFT-like descriptors for the matching tests and benchmarks.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include "features/types.h"

namespace anchorloc::test {

// `num` descriptors drawn as COLMAP stores them: non-negative unit vectors
// times 512, rounded and clamped to 255.
inline FeatureDescriptors RandomDescriptors(int num, std::mt19937* rng) {
  std::gamma_distribution<float> gamma(0.5f, 1.0f);  // sparse, SIFT-like bins
  FeatureDescriptors descriptors(num, 128);
  for (int i = 0; i < num; ++i) {
    Eigen::Matrix<float, 1, 128> values;
    for (int d = 0; d < 128; ++d) {
      values(d) = gamma(*rng);
    }
    values.normalize();
    for (int d = 0; d < 128; ++d) {
      descriptors(i, d) = static_cast<uint8_t>(std::min(255.0f, std::round(512.0f * values(d))));
    }
  }
  return descriptors;
}

// A copy of `descriptor` with every value moved by up to +-`noise` (clamped).
inline Eigen::Matrix<uint8_t, 1, 128> PerturbDescriptor(
    const Eigen::Matrix<uint8_t, 1, 128>& descriptor, int noise, std::mt19937* rng) {
  std::uniform_int_distribution<int> offset(-noise, noise);
  Eigen::Matrix<uint8_t, 1, 128> result;
  for (int d = 0; d < 128; ++d) {
    result(d) =
        static_cast<uint8_t>(std::clamp(static_cast<int>(descriptor(d)) + offset(*rng), 0, 255));
  }
  return result;
}

}  // namespace anchorloc::test
