// Uniform random sampling of minimal subsets for RANSAC, repeatable from a seed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <glog/logging.h>

namespace anchorloc {

// Draws subsets of `num_samples_per_draw` distinct indices out of
// [0, num_total), each subset equally likely. The sequence depends only on the
// seed: std::mt19937_64's output is fixed by the C++ standard and the bounded
// integers are derived without std::uniform_int_distribution (whose algorithm
// is implementation-defined), so runs are identical across platforms.
class RandomSampler {
 public:
  RandomSampler(size_t num_samples_per_draw, uint64_t seed)
      : num_samples_per_draw_(num_samples_per_draw), rng_(seed) {}

  // Prepares sampling from num_total >= num_samples_per_draw items.
  void Initialize(size_t num_total) {
    CHECK_GE(num_total, num_samples_per_draw_);
    pool_.resize(num_total);
    for (size_t i = 0; i < num_total; ++i) pool_[i] = i;
  }

  // Number of distinct subsets, C(num_total, num_samples_per_draw), saturated
  // at the largest size_t.
  size_t MaxNumSamples() const {
    const size_t n = pool_.size();
    const size_t k = num_samples_per_draw_;
    double count = 1.0;
    for (size_t i = 0; i < k; ++i) {
      count *= static_cast<double>(n - i) / static_cast<double>(i + 1);
    }
    return count >= static_cast<double>(std::numeric_limits<size_t>::max())
               ? std::numeric_limits<size_t>::max()
               : static_cast<size_t>(count + 0.5);
  }

  // Writes one subset of distinct indices (a partial Fisher-Yates shuffle of
  // the pool; any pool order yields uniformly distributed subsets).
  void Sample(std::vector<size_t>* indices) {
    indices->resize(num_samples_per_draw_);
    const size_t n = pool_.size();
    for (size_t i = 0; i < num_samples_per_draw_; ++i) {
      const size_t j = i + UniformIndex(n - i);
      std::swap(pool_[i], pool_[j]);
      (*indices)[i] = pool_[i];
    }
  }

  // Writes the X and Y values of one random subset.
  template <typename X_t, typename Y_t>
  void SampleXY(const std::vector<X_t>& X, const std::vector<Y_t>& Y, std::vector<X_t>* X_rand,
                std::vector<Y_t>* Y_rand) {
    Sample(&indices_);
    X_rand->resize(num_samples_per_draw_);
    Y_rand->resize(num_samples_per_draw_);
    for (size_t i = 0; i < num_samples_per_draw_; ++i) {
      (*X_rand)[i] = X[indices_[i]];
      (*Y_rand)[i] = Y[indices_[i]];
    }
  }

 private:
  // Uniform integer in [0, range) by Lemire's multiply-and-reject method
  // ("Fast random integer generation in an interval", ACM TOMACS 2019).
  size_t UniformIndex(uint64_t range) {
    unsigned __int128 product = static_cast<unsigned __int128>(rng_()) * range;
    uint64_t low = static_cast<uint64_t>(product);
    if (low < range) {
      const uint64_t threshold = (0 - range) % range;
      while (low < threshold) {
        product = static_cast<unsigned __int128>(rng_()) * range;
        low = static_cast<uint64_t>(product);
      }
    }
    return static_cast<size_t>(product >> 64);
  }

  size_t num_samples_per_draw_;
  std::mt19937_64 rng_;
  std::vector<size_t> pool_;
  std::vector<size_t> indices_;
};

}  // namespace anchorloc
