// Template definitions of estimators/ransac.h; include ransac.h, not this.
#pragma once

#include "estimators/ransac.h"
#include "util/option_check.h"

namespace anchorloc {

template <typename E, typename S, typename Sa, typename L>
RANSAC<E, S, Sa, L>::RANSAC(const RANSACOptions& options)
    : sampler(static_cast<size_t>(E::kMinNumSamples), Seed(options.random_seed)),
      options_(options) {
  ThrowIfInvalid(options, "RANSACOptions");
  // The worst assumed inlier ratio bounds the trials, as in COLMAP; the
  // minimum number of trials still wins over that bound.
  constexpr size_t kNumTotal = 100000;
  const size_t bound = ComputeRansacNumTrials(
      static_cast<size_t>(options.min_inlier_ratio * kNumTotal), kNumTotal, E::kMinNumSamples,
      options.confidence, options.dyn_num_trials_multiplier);
  max_num_trials_ =
      std::min(options.max_num_trials, std::max({options.min_num_trials, bound, size_t{1}}));
}

template <typename E, typename S, typename Sa, typename L>
typename RANSAC<E, S, Sa, L>::Report RANSAC<E, S, Sa, L>::Estimate(const std::vector<X_t>& X,
                                                                   const std::vector<Y_t>& Y) {
  CHECK_EQ(X.size(), Y.size());
  const size_t num_total = X.size();
  Report report;
  if (num_total < static_cast<size_t>(E::kMinNumSamples)) return report;

  const double max_residual = options_.max_error * options_.max_error;
  typename S::Support best_support;
  M_t& best_model = report.model;
  bool has_model = false;
  std::vector<double> residuals;
  std::vector<double> best_residuals;
  std::vector<X_t> X_rand;
  std::vector<Y_t> Y_rand;
  std::vector<M_t> sample_models;

  sampler.Initialize(num_total);
  const size_t max_num_trials = std::min(max_num_trials_, sampler.MaxNumSamples());
  size_t dyn_max_num_trials = max_num_trials;

  size_t trial = 0;
  for (; trial < max_num_trials; ++trial) {
    if (trial >= dyn_max_num_trials && trial >= options_.min_num_trials) break;
    sampler.SampleXY(X, Y, &X_rand, &Y_rand);
    sample_models.clear();
    estimator.Estimate(X_rand, Y_rand, &sample_models);
    for (const M_t& sample_model : sample_models) {
      estimator.Residuals(X, Y, sample_model, &residuals);
      CHECK_EQ(residuals.size(), num_total);
      const auto support = support_measurer.Evaluate(residuals, max_residual);
      if (!support_measurer.IsLeftBetter(support, best_support)) continue;
      best_support = support;
      best_model = sample_model;
      has_model = true;
      std::swap(residuals, best_residuals);
      if constexpr (kHasLocal) {
        if (best_support.num_inliers > static_cast<size_t>(E::kMinNumSamples) &&
            best_support.num_inliers >= static_cast<size_t>(L::kMinNumSamples)) {
          LocalOptimize(X, Y, max_residual, &best_support, &best_model, &best_residuals);
          ++report.num_local_optimizations;
        }
      }
      dyn_max_num_trials =
          ComputeRansacNumTrials(best_support.num_inliers, num_total, E::kMinNumSamples,
                                 options_.confidence, options_.dyn_num_trials_multiplier);
    }
  }

  report.num_trials = trial;
  report.support = best_support;
  if (!has_model || best_support.num_inliers < static_cast<size_t>(E::kMinNumSamples)) {
    return report;
  }
  report.success = true;
  report.inlier_mask.resize(num_total);
  for (size_t i = 0; i < num_total; ++i) {
    report.inlier_mask[i] = best_residuals[i] <= max_residual;
  }
  return report;
}

template <typename E, typename S, typename Sa, typename L>
void RANSAC<E, S, Sa, L>::LocalOptimize(const std::vector<X_t>& X, const std::vector<Y_t>& Y,
                                        double max_residual, typename S::Support* best_support,
                                        M_t* best_model, std::vector<double>* best_residuals) {
  if constexpr (kHasLocal) {
    for (int iteration = 0; iteration < kMaxNumLocalIterations; ++iteration) {
      X_inlier_.clear();
      Y_inlier_.clear();
      for (size_t i = 0; i < X.size(); ++i) {
        if ((*best_residuals)[i] <= max_residual) {
          X_inlier_.push_back(X[i]);
          Y_inlier_.push_back(Y[i]);
        }
      }
      if (X_inlier_.size() < static_cast<size_t>(L::kMinNumSamples)) return;

      local_models_.clear();
      if constexpr (internal::HasRefine<L>::value) {
        M_t refined = *best_model;
        if (local_estimator.Refine(X_inlier_, Y_inlier_, &refined)) {
          local_models_.push_back(refined);
        }
      } else {
        local_estimator.Estimate(X_inlier_, Y_inlier_, &local_models_);
      }

      const size_t previous_num_inliers = best_support->num_inliers;
      for (const M_t& local_model : local_models_) {
        local_estimator.Residuals(X, Y, local_model, &local_residuals_);
        CHECK_EQ(local_residuals_.size(), X.size());
        const auto support = support_measurer.Evaluate(local_residuals_, max_residual);
        if (support_measurer.IsLeftBetter(support, *best_support)) {
          *best_support = support;
          *best_model = local_model;
          std::swap(local_residuals_, *best_residuals);
        }
      }
      // Refitting only helps again if the inlier set grew.
      if (best_support->num_inliers <= previous_num_inliers) return;
    }
  }
}

}  // namespace anchorloc
