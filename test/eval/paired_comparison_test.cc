// ComparePaired: the error ratio is the geometric mean of the frames'
// ratios, its bootstrap interval holds it, and the share of resamples with
// the first method's median at most the other's is 1 where the first is
// closer on every frame, about a half where both draw from one distribution,
// and at most each single share for "every other method". Bad inputs throw.
#include "eval/paired_comparison.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

TEST(ComparePaired, HalvedErrorsGiveRatioOneHalfOnEveryResample) {
  const std::vector<double> first = {1, 2, 3, 4, 5};
  const PairedComparisons result = ComparePaired(first, {{2, 4, 6, 8, 10}});
  ASSERT_EQ(result.against.size(), 1u);
  const PairedComparison& comparison = result.against[0];
  EXPECT_EQ(comparison.num_frames, 5u);
  EXPECT_EQ(comparison.num_first_closer, 5u);
  // Every frame's ratio is 0.5, so is every resample's mean (to rounding).
  EXPECT_NEAR(comparison.error_ratio, 0.5, 1e-12);
  EXPECT_NEAR(comparison.error_ratio_low, 0.5, 1e-12);
  EXPECT_NEAR(comparison.error_ratio_high, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(comparison.median_at_most_share, 1.0);
  EXPECT_DOUBLE_EQ(result.median_at_most_all_share, 1.0);
}

TEST(ComparePaired, RatioIsTheGeometricMeanAndItsIntervalHoldsIt) {
  const std::vector<double> first = {1.0, 3.0, 2.0, 0.5, 4.0, 2.5, 1.5, 3.5};
  const std::vector<double> other = {2.0, 2.0, 2.5, 1.0, 3.0, 3.0, 1.0, 5.0};
  double sum = 0.0;
  size_t closer = 0;
  for (size_t f = 0; f < first.size(); ++f) {
    sum += std::log(first[f] / other[f]);
    closer += first[f] < other[f] ? 1 : 0;
  }
  const PairedComparisons forward = ComparePaired(first, {other});
  const PairedComparison& comparison = forward.against[0];
  EXPECT_EQ(comparison.num_first_closer, closer);
  EXPECT_NEAR(comparison.error_ratio, std::exp(sum / 8.0), 1e-12);
  EXPECT_LT(comparison.error_ratio_low, comparison.error_ratio);
  EXPECT_GT(comparison.error_ratio_high, comparison.error_ratio);
  EXPECT_GT(comparison.median_at_most_share, 0.0);
  EXPECT_LT(comparison.median_at_most_share, 1.0);
  // The other way round: the reciprocal ratio; the same seed draws the same
  // resamples, so the interval is the reciprocal one too (1e-9 relative).
  const PairedComparison backward = ComparePaired(other, {first}).against[0];
  EXPECT_NEAR(backward.error_ratio * comparison.error_ratio, 1.0, 1e-12);
  EXPECT_NEAR(backward.error_ratio_low * comparison.error_ratio_high, 1.0, 1e-9);
  EXPECT_NEAR(backward.error_ratio_high * comparison.error_ratio_low, 1.0, 1e-9);
  // Each resample has one method's median at most the other's, both if tied.
  EXPECT_GE(backward.median_at_most_share + comparison.median_at_most_share, 1.0);
  // Repeatable with the seed.
  const PairedComparison again = ComparePaired(first, {other}).against[0];
  EXPECT_EQ(again.error_ratio_low, comparison.error_ratio_low);
  EXPECT_EQ(again.median_at_most_share, comparison.median_at_most_share);
}

TEST(ComparePaired, MethodsOfOneDistributionWinAboutHalfTheResamples) {
  // 100 draws of 20 frames, three methods' errors from one Rayleigh
  // distribution (seeded), 500 resamples each. The first's median is at
  // most the other's in a half of the resamples on average over the draws
  // (one draw's share follows its own medians), at most both others' in a
  // third, and the 95% interval of the ratio holds the true 1 in about 95%
  // of the draws. Bounds: 0.42 to 0.58, 0.25 to 0.42, at least 85% (the
  // means' standard errors are about 0.03; seen 0.55, 0.35 and 96%).
  std::mt19937 random(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto errors = [&] {
    std::vector<double> values;
    for (int f = 0; f < 20; ++f) values.push_back(std::hypot(normal(random), normal(random)));
    return values;
  };
  PairedComparisonOptions options;
  options.num_resamples = 500;
  constexpr int kNumDraws = 100;
  double share_sum = 0.0;
  double all_share_sum = 0.0;
  int num_covered = 0;
  for (int draw = 0; draw < kNumDraws; ++draw) {
    const std::vector<double> first = errors();
    const PairedComparisons result = ComparePaired(first, {errors(), errors()}, options);
    ASSERT_EQ(result.against.size(), 2u);
    const PairedComparison& comparison = result.against[0];
    share_sum += comparison.median_at_most_share;
    all_share_sum += result.median_at_most_all_share;
    EXPECT_LE(result.median_at_most_all_share, comparison.median_at_most_share);
    EXPECT_LE(comparison.error_ratio_low, comparison.error_ratio_high);
    num_covered += comparison.error_ratio_low <= 1.0 && comparison.error_ratio_high >= 1.0;
  }
  EXPECT_GT(share_sum / kNumDraws, 0.42);
  EXPECT_LT(share_sum / kNumDraws, 0.58);
  EXPECT_GT(all_share_sum / kNumDraws, 0.25);
  EXPECT_LT(all_share_sum / kNumDraws, 0.42);
  EXPECT_GE(num_covered, 85);
}

TEST(ComparePaired, ZeroErrorsAreFlooredAndNoFrameGivesNaN) {
  const PairedComparison floored = ComparePaired({0.0, 1.0}, {{1.0, 1.0}}).against[0];
  EXPECT_TRUE(std::isfinite(floored.error_ratio));
  EXPECT_NEAR(floored.error_ratio, std::sqrt(1e-6), 1e-12);  // floor 1e-6 mm
  const PairedComparisons empty = ComparePaired({}, {{}});
  ASSERT_EQ(empty.against.size(), 1u);
  EXPECT_EQ(empty.against[0].num_frames, 0u);
  EXPECT_TRUE(std::isnan(empty.against[0].error_ratio));
  EXPECT_TRUE(std::isnan(empty.median_at_most_all_share));
  EXPECT_TRUE(std::isnan(ComparePaired({1.0}, {}).median_at_most_all_share));
}

TEST(ComparePaired, RefusesBadInputs) {
  EXPECT_THROW(ComparePaired({1.0, 2.0}, {{1.0}}), Error);
  EXPECT_THROW(ComparePaired({1.0, -2.0}, {{1.0, 1.0}}), Error);
  EXPECT_THROW(ComparePaired({1.0, NAN}, {{1.0, 1.0}}), Error);
  EXPECT_THROW(ComparePaired({1.0}, {{NAN}}), Error);
  PairedComparisonOptions options;
  options.num_resamples = 0;
  EXPECT_THROW(ComparePaired({1.0}, {{1.0}}, options), Error);
  options = PairedComparisonOptions();
  options.interval_outside_share = 1.0;
  EXPECT_THROW(ComparePaired({1.0}, {{1.0}}, options), Error);
}

}  // namespace
}  // namespace anchorloc
