#include "eval/paired_comparison.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "eval/trajectory_evaluation.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool PairedComparisonOptions::Check() const {
  CHECK_OPTION_GE(num_resamples, 1);
  CHECK_OPTION_GT(interval_outside_share, 0);
  CHECK_OPTION_LT(interval_outside_share, 1);
  CHECK_OPTION_GT(min_error_mm, 0);
  CHECK_OPTION_FINITE(min_error_mm);
  return true;
}

namespace {

// The value below which a share q of the sorted `values` lies (linear
// interpolation between the nearest ranks).
double Quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(position));
  const size_t above = std::min(below + 1, values.size() - 1);
  const double t = position - static_cast<double>(below);
  return (1.0 - t) * values[below] + t * values[above];
}

}  // namespace

PairedComparisons ComparePaired(const std::vector<double>& first,
                                const std::vector<std::vector<double>>& others,
                                const PairedComparisonOptions& options) {
  ThrowIfInvalid(options, "paired comparison options");
  const size_t num_frames = first.size();
  for (size_t k = 0; k < others.size(); ++k) {
    if (others[k].size() != num_frames) {
      ThrowError("ComparePaired: method ", k + 1, " has ", others[k].size(), " errors, the first ",
                 num_frames);
    }
  }
  const auto check_error = [](double error) {
    if (!(error >= 0)) ThrowError("ComparePaired: an error is ", error, " (must be >= 0)");
  };
  for (const double error : first) check_error(error);
  for (const std::vector<double>& errors : others) {
    for (const double error : errors) check_error(error);
  }

  PairedComparisons result;
  result.against.resize(others.size());
  if (num_frames == 0) return result;
  const auto floored_log = [&](double error) {
    return std::log(std::max(error, options.min_error_mm));
  };
  // log(first / other) a frame, for each other method.
  std::vector<std::vector<double>> log_ratios(others.size(), std::vector<double>(num_frames));
  for (size_t k = 0; k < others.size(); ++k) {
    PairedComparison& comparison = result.against[k];
    comparison.num_frames = num_frames;
    double sum = 0.0;
    for (size_t f = 0; f < num_frames; ++f) {
      log_ratios[k][f] = floored_log(first[f]) - floored_log(others[k][f]);
      sum += log_ratios[k][f];
      comparison.num_first_closer += first[f] < others[k][f] ? 1 : 0;
    }
    comparison.error_ratio = std::exp(sum / static_cast<double>(num_frames));
  }

  // Every method is resampled on the same frames.
  std::mt19937_64 random(options.seed);
  std::uniform_int_distribution<size_t> draw(0, num_frames - 1);
  std::vector<size_t> sample(num_frames);
  std::vector<std::vector<double>> resampled_ratios(others.size());
  std::vector<size_t> num_at_most(others.size(), 0);
  size_t num_at_most_all = 0;
  std::vector<double> values(num_frames);
  const auto resampled_median = [&](const std::vector<double>& errors) {
    for (size_t i = 0; i < num_frames; ++i) values[i] = errors[sample[i]];
    return Median(values);
  };
  for (int r = 0; r < options.num_resamples; ++r) {
    for (size_t& f : sample) f = draw(random);
    const double first_median = resampled_median(first);
    bool at_most_all = true;
    for (size_t k = 0; k < others.size(); ++k) {
      double sum = 0.0;
      for (const size_t f : sample) sum += log_ratios[k][f];
      resampled_ratios[k].push_back(std::exp(sum / static_cast<double>(num_frames)));
      const bool at_most = first_median <= resampled_median(others[k]);
      num_at_most[k] += at_most ? 1 : 0;
      at_most_all = at_most_all && at_most;
    }
    num_at_most_all += at_most_all ? 1 : 0;
  }
  const double num_resamples = static_cast<double>(options.num_resamples);
  for (size_t k = 0; k < others.size(); ++k) {
    PairedComparison& comparison = result.against[k];
    comparison.error_ratio_low =
        Quantile(resampled_ratios[k], 0.5 * options.interval_outside_share);
    comparison.error_ratio_high =
        Quantile(resampled_ratios[k], 1.0 - 0.5 * options.interval_outside_share);
    comparison.median_at_most_share = static_cast<double>(num_at_most[k]) / num_resamples;
  }
  if (!others.empty()) {
    result.median_at_most_all_share = static_cast<double>(num_at_most_all) / num_resamples;
  }
  return result;
}

}  // namespace anchorloc
