// RANSAC and LO-RANSAC in the style of COLMAP (src/optim/ransac.h, loransac.h).
//
// RANSAC: Fischler & Bolles, "Random Sample Consensus", CACM 1981.
// LO-RANSAC: Chum, Matas & Kittler, "Locally Optimized RANSAC", DAGM 2003.
//
// Estimator concept (both the minimal and the local estimator):
//
//   struct Estimator {
//     static const int kMinNumSamples;  // Points needed by Estimate.
//     using X_t = ...;                  // Independent variable, e.g. a ray.
//     using Y_t = ...;                  // Dependent variable, e.g. a 3D point.
//     using M_t = ...;                  // Model, e.g. cam_from_world.
//     // Appends zero or more models fitting X[i] <-> Y[i] (clears first).
//     static void Estimate(const std::vector<X_t>& X,
//                          const std::vector<Y_t>& Y, std::vector<M_t>* models);
//     // Squared residual of every pair under the model (resizes residuals).
//     static void Residuals(const std::vector<X_t>& X,
//                           const std::vector<Y_t>& Y, const M_t& model,
//                           std::vector<double>* residuals);
//   };
//
// The functions may also be non-static members; RANSAC calls them on its
// `estimator` / `local_estimator` objects. A local estimator may in addition
// provide
//     static bool Refine(const std::vector<X_t>& X, const std::vector<Y_t>& Y,
//                        M_t* model);
// which improves *model (the current best) on the inliers X, Y; when present
// it is used instead of Estimate in the local optimisation. The local
// estimator must share X_t, Y_t, M_t and the residual definition.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include <glog/logging.h>

#include "estimators/random_sampler.h"
#include "util/error.h"

namespace anchorloc {

struct RANSACOptions {
  // Largest residual (not squared; in the estimator's units, e.g. normalized
  // image-plane units or meters) at which a pair counts as an inlier. Must
  // be > 0.
  double max_error = 0.0;

  // Inlier ratio assumed at worst; bounds the number of trials needed at the
  // given confidence (in [0, 1]; 0 leaves max_num_trials as the only bound).
  double min_inlier_ratio = 0.1;

  // Probability (in (0, 1]) that at least one drawn sample is outlier-free
  // when the adaptive stopping criterion ends the loop (1: never stop early).
  double confidence = 0.99;

  // Factor (> 0) on the adaptively computed number of trials.
  double dyn_num_trials_multiplier = 3.0;

  // Bounds on the number of random trials (min <= max, max >= 1).
  size_t min_num_trials = 0;
  size_t max_num_trials = std::numeric_limits<size_t>::max();

  // Seed of the sampler's generator: equal seeds give identical runs;
  // -1 seeds from std::random_device (not repeatable).
  int64_t random_seed = 0;

  // True if every field is in its valid range (NaN is rejected).
  bool Check() const;
};

// Number of trials after which, with probability `confidence`, at least one
// sample of `num_samples_per_model` was drawn from the inliers alone, given
// num_inliers out of num_total pairs, times `multiplier`. Saturates at the
// largest size_t.
size_t ComputeRansacNumTrials(size_t num_inliers, size_t num_total, size_t num_samples_per_model,
                              double confidence, double multiplier);

// Scores a model by its inlier count, ties broken by the smaller sum of
// squared inlier residuals.
struct InlierSupportMeasurer {
  struct Support {
    size_t num_inliers = 0;
    double residual_sum = std::numeric_limits<double>::max();
  };
  // Counts residuals <= max_residual (both squared) and sums them.
  static Support Evaluate(const std::vector<double>& residuals, double max_residual);
  // True if support1 is strictly better than support2.
  static bool IsLeftBetter(const Support& support1, const Support& support2);
};

// MSAC scoring (Torr & Zisserman, CVIU 2000): the sum of squared residuals
// truncated at max_residual; smaller is better.
struct MEstimatorSupportMeasurer {
  struct Support {
    size_t num_inliers = 0;
    double score = std::numeric_limits<double>::max();
  };
  // Counts the inliers and sums min(residual, max_residual).
  static Support Evaluate(const std::vector<double>& residuals, double max_residual);
  // True if support1 has the strictly smaller score.
  static bool IsLeftBetter(const Support& support1, const Support& support2);
};

namespace internal {

// Marks a RANSAC without local optimisation.
struct NoLocalEstimator {};

template <typename L, typename = void>
struct HasRefine : std::false_type {};
template <typename L>
struct HasRefine<
    L, std::void_t<decltype(std::declval<L&>().Refine(
           std::declval<const std::vector<typename L::X_t>&>(),
           std::declval<const std::vector<typename L::Y_t>&>(), std::declval<typename L::M_t*>()))>>
    : std::true_type {};

}  // namespace internal

// Robust model fitting; with a LocalEstimator it is LO-RANSAC: each time a
// sample yields a new best model, the local estimator is fitted to that
// model's inliers, repeatedly while the inlier set grows.
template <typename Estimator, typename SupportMeasurer = InlierSupportMeasurer,
          typename Sampler = RandomSampler, typename LocalEstimator = internal::NoLocalEstimator>
class RANSAC {
 public:
  using X_t = typename Estimator::X_t;
  using Y_t = typename Estimator::Y_t;
  using M_t = typename Estimator::M_t;

  struct Report {
    // True if a model with at least kMinNumSamples inliers was found.
    bool success = false;
    // Random samples drawn.
    size_t num_trials = 0;
    // Local optimisations run (0 without a local estimator).
    size_t num_local_optimizations = 0;
    typename SupportMeasurer::Support support;
    // inlier_mask[i] != 0 if pair i is an inlier of `model`.
    std::vector<char> inlier_mask;
    M_t model{};
  };

  // Throws anchorloc::Error if !options.Check().
  explicit RANSAC(const RANSACOptions& options);

  // Fits a model to the pairs X[i] <-> Y[i] (equal sizes).
  Report Estimate(const std::vector<X_t>& X, const std::vector<Y_t>& Y);

  Estimator estimator;
  LocalEstimator local_estimator;
  SupportMeasurer support_measurer;
  Sampler sampler;

 private:
  static constexpr bool kHasLocal = !std::is_same_v<LocalEstimator, internal::NoLocalEstimator>;
  // Bound on the repeated local optimisations per new best model.
  static constexpr int kMaxNumLocalIterations = 10;

  static uint64_t Seed(int64_t random_seed) {
    if (random_seed >= 0) return static_cast<uint64_t>(random_seed);
    std::random_device device;
    return (static_cast<uint64_t>(device()) << 32) | device();
  }

  // Improves *best_model from the inliers of *best_residuals.
  void LocalOptimize(const std::vector<X_t>& X, const std::vector<Y_t>& Y, double max_residual,
                     typename SupportMeasurer::Support* best_support, M_t* best_model,
                     std::vector<double>* best_residuals);

  RANSACOptions options_;
  size_t max_num_trials_ = 0;
  std::vector<X_t> X_inlier_;
  std::vector<Y_t> Y_inlier_;
  std::vector<double> local_residuals_;
  std::vector<M_t> local_models_;
};

// LO-RANSAC with the local estimator first, as COLMAP spells it.
template <typename Estimator, typename LocalEstimator,
          typename SupportMeasurer = InlierSupportMeasurer, typename Sampler = RandomSampler>
using LORANSAC = RANSAC<Estimator, SupportMeasurer, Sampler, LocalEstimator>;

}  // namespace anchorloc

#include "estimators/ransac_impl.h"
