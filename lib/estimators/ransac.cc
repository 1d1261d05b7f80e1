#include "estimators/ransac.h"

#include <cmath>

#include "util/option_check.h"

namespace anchorloc {

bool RANSACOptions::Check() const {
  // Written so that NaN fails every comparison.
  CHECK_OPTION_GT(max_error, 0.0);
  CHECK_OPTION_FINITE(max_error);
  CHECK_OPTION_GE(min_inlier_ratio, 0.0);
  CHECK_OPTION_LE(min_inlier_ratio, 1.0);
  CHECK_OPTION_GT(confidence, 0.0);
  CHECK_OPTION_LE(confidence, 1.0);
  CHECK_OPTION_GT(dyn_num_trials_multiplier, 0.0);
  CHECK_OPTION_FINITE(dyn_num_trials_multiplier);
  CHECK_OPTION_GE(max_num_trials, 1);
  CHECK_OPTION_LE(min_num_trials, max_num_trials);
  CHECK_OPTION_GE(random_seed, -1);
  return true;
}

size_t ComputeRansacNumTrials(size_t num_inliers, size_t num_total, size_t num_samples_per_model,
                              double confidence, double multiplier) {
  constexpr size_t kMax = std::numeric_limits<size_t>::max();
  if (num_total == 0) return kMax;
  const double inlier_ratio = static_cast<double>(num_inliers) / static_cast<double>(num_total);
  const double all_inlier_probability =
      std::pow(inlier_ratio, static_cast<double>(num_samples_per_model));
  if (all_inlier_probability >= 1.0) return 1;
  if (all_inlier_probability <= 0.0) return kMax;
  // log1p keeps precision when the all-inlier probability is tiny.
  const double num_trials =
      std::log(1.0 - confidence) / std::log1p(-all_inlier_probability) * multiplier;
  if (!(num_trials < static_cast<double>(kMax))) return kMax;
  return static_cast<size_t>(std::ceil(num_trials));
}

InlierSupportMeasurer::Support InlierSupportMeasurer::Evaluate(const std::vector<double>& residuals,
                                                               double max_residual) {
  Support support;
  support.residual_sum = 0.0;
  for (const double residual : residuals) {
    if (residual <= max_residual) {
      ++support.num_inliers;
      support.residual_sum += residual;
    }
  }
  return support;
}

bool InlierSupportMeasurer::IsLeftBetter(const Support& support1, const Support& support2) {
  if (support1.num_inliers != support2.num_inliers) {
    return support1.num_inliers > support2.num_inliers;
  }
  return support1.residual_sum < support2.residual_sum;
}

MEstimatorSupportMeasurer::Support MEstimatorSupportMeasurer::Evaluate(
    const std::vector<double>& residuals, double max_residual) {
  Support support;
  support.score = 0.0;
  for (const double residual : residuals) {
    if (residual <= max_residual) {
      ++support.num_inliers;
      support.score += residual;
    } else {
      support.score += max_residual;
    }
  }
  return support;
}

bool MEstimatorSupportMeasurer::IsLeftBetter(const Support& support1, const Support& support2) {
  return support1.score < support2.score;
}

}  // namespace anchorloc
