// Paired comparison of two methods' errors on the same frames, with a
// bootstrap over the frames (Efron, "Bootstrap methods: another look at the
// jackknife", Ann. Statist. 1979) for how far the order of their medians
// holds: a median over a few frames moves by more than the gap between close
// methods.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace anchorloc {

struct PairedComparisonOptions {
  // Bootstrap resamples of the frames (each the same number of frames,
  // drawn with replacement, the same frames for every method). A share's
  // standard error is at most 0.5 percentage points with 10,000 (on
  // Herz-Jesus-P8's 5 frames 2,000 gave 51.2%, 10,000 49.5% and 200,000
  // 48.2%, where the 3,125 resamples there are give 48.1%).
  int num_resamples = 10000;
  // Seeds the resampling: the same inputs give the same figures.
  uint64_t seed = 1;
  // Share of the resampled error ratios outside the interval, half on each
  // side (0.05: a 95% interval).
  double interval_outside_share = 0.05;
  // Errors are floored at this before their ratio is taken (mm): a frame a
  // method hits exactly would otherwise make the ratio zero or infinite.
  double min_error_mm = 1e-6;

  bool Check() const;
};

// `first` against each of the others over the same frames.
struct PairedComparison {
  size_t num_frames = 0;
  size_t num_first_closer = 0;  // frames where first's error < the other's
  // exp(mean over frames of log(first / other)): below 1 where first is closer.
  double error_ratio = std::numeric_limits<double>::quiet_NaN();
  // The bootstrap interval of error_ratio.
  double error_ratio_low = std::numeric_limits<double>::quiet_NaN();
  double error_ratio_high = std::numeric_limits<double>::quiet_NaN();
  // Share of the resamples in which first's median error is at most the
  // other's.
  double median_at_most_share = std::numeric_limits<double>::quiet_NaN();
};

struct PairedComparisons {
  std::vector<PairedComparison> against;  // one per other method, in order
  // Share of the resamples in which first's median is at most every other
  // method's median (the least of them); NaN without another method.
  double median_at_most_all_share = std::numeric_limits<double>::quiet_NaN();
};

// `first[f]` and `others[k][f]` are the errors (mm) of frame f; every vector
// must have first's size. With no frame, every figure is NaN and the counts 0.
// Throws anchorloc::Error on differing sizes, a negative or NaN error, or
// options that fail Check().
PairedComparisons ComparePaired(const std::vector<double>& first,
                                const std::vector<std::vector<double>>& others,
                                const PairedComparisonOptions& options = {});

}  // namespace anchorloc
