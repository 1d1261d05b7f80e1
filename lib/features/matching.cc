#include "features/matching.h"

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

#include "features/matching_kernels.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// Tiles of the similarity matrix small enough (1 MiB) to stay in L2 cache
// while they are scanned right after the GEMM that wrote them.
constexpr Eigen::Index kTileRows = 256;
constexpr Eigen::Index kTileCols = 1024;
// Below this many descriptor pairs a second thread costs more than it saves.
constexpr double kMinPairsPerThread = 1 << 20;

using FloatDescriptors = Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>;

// Per-column TopTwo over the rows seen so far, stored as separate arrays so
// the column update vectorizes.
struct ColumnStates {
  explicit ColumnStates(Eigen::Index num_cols)
      : best(num_cols, 0.0f), second(num_cols, 0.0f), index(num_cols, -1) {}
  std::vector<float> best;
  std::vector<float> second;
  std::vector<int> index;
};

// Scans rows [row_begin, row_end) of descriptors1 against all of descriptors2.
void ScanRows(const FeatureDescriptors& descriptors1, const FloatDescriptors& descriptors2,
              Eigen::Index row_begin, Eigen::Index row_end, const TileFilter& filter,
              TopTwo* row_states, ColumnStates* column_states) {
  const FloatDescriptors rows1 =
      descriptors1.middleRows(row_begin, row_end - row_begin).cast<float>();
  std::vector<float> buffer(kTileRows * kTileCols);
  for (Eigen::Index r0 = row_begin; r0 < row_end; r0 += kTileRows) {
    const Eigen::Index num_rows = std::min(kTileRows, row_end - r0);
    for (Eigen::Index c0 = 0; c0 < descriptors2.rows(); c0 += kTileCols) {
      const Eigen::Index num_cols = std::min(kTileCols, descriptors2.rows() - c0);
      SimilarityTile tile(buffer.data(), num_rows, num_cols);
      // Products of uint8 values summed over 128 dimensions stay below 2^24,
      // so float arithmetic yields the exact integer dot products.
      ComputeSimilarityTile(rows1.data() + (r0 - row_begin) * kSiftDescriptorDim, num_rows,
                            descriptors2.data() + c0 * kSiftDescriptorDim, num_cols,
                            kSiftDescriptorDim, tile.data());
      if (filter) {
        filter(r0, c0, tile);
      }
      ScanSimilarityTile(tile.data(), static_cast<int>(num_rows), static_cast<int>(num_cols),
                         static_cast<int>(r0), static_cast<int>(c0), row_states,
                         column_states->best.data(), column_states->second.data(),
                         column_states->index.data());
    }
  }
}

// For each descriptor, its neighbour index if it passes the tests, else -1.
std::vector<int> OneWayMatches(const TopTwo* states, size_t num_states, float max_ratio,
                               float max_distance) {
  std::vector<int> matches(num_states, -1);
  for (size_t i = 0; i < num_states; ++i) {
    if (states[i].index >= 0 &&
        PassesMatchTests(states[i].best, states[i].second, max_ratio, max_distance)) {
      matches[i] = states[i].index;
    }
  }
  return matches;
}

int NumThreads(const FeatureMatchingOptions& options, Eigen::Index rows1, Eigen::Index rows2) {
  int num_threads = options.num_threads;
  if (num_threads <= 0) {
    num_threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  }
  const double num_pairs = static_cast<double>(rows1) * static_cast<double>(rows2);
  const double max_by_work = std::max(1.0, num_pairs / kMinPairsPerThread);
  const Eigen::Index num_row_tiles = (rows1 + kTileRows - 1) / kTileRows;
  const double max_threads = std::min(max_by_work, static_cast<double>(num_row_tiles));
  return static_cast<int>(std::min(static_cast<double>(num_threads), max_threads));
}

}  // namespace

bool FeatureMatchingOptions::Check() const {
  CHECK_OPTION_GT(max_ratio, 0.0);
  CHECK_OPTION_LE(max_ratio, 1.0);
  CHECK_OPTION_GT(max_distance, 0.0);
  return true;
}

float DescriptorDistanceFromDot(float dot) {
  // COLMAP's descriptors are unit vectors scaled by 512.
  constexpr float kDotNormalization = 1.0f / (512.0f * 512.0f);
  return std::acos(std::min(kDotNormalization * dot, 1.0f));
}

bool PassesMatchTests(float best_dot, float second_dot, float max_ratio, float max_distance) {
  const float best_distance = DescriptorDistanceFromDot(best_dot);
  if (best_distance > max_distance) {
    return false;
  }
  // ">=" rejects ties (best == second), as COLMAP does.
  return best_distance < max_ratio * DescriptorDistanceFromDot(second_dot);
}

int DescriptorDot(const uint8_t* descriptor1, const uint8_t* descriptor2) {
  int dot = 0;
  for (int d = 0; d < 128; ++d) {
    dot += static_cast<int>(descriptor1[d]) * static_cast<int>(descriptor2[d]);
  }
  return dot;
}

std::vector<FeatureMatch> MatchDescriptors(const FeatureDescriptors& descriptors1,
                                           const FeatureDescriptors& descriptors2,
                                           const FeatureMatchingOptions& options) {
  return MatchDescriptorsFiltered(descriptors1, descriptors2, options, TileFilter());
}

std::vector<FeatureMatch> MatchDescriptorsFiltered(const FeatureDescriptors& descriptors1,
                                                   const FeatureDescriptors& descriptors2,
                                                   const FeatureMatchingOptions& options,
                                                   const TileFilter& filter) {
  ThrowIfInvalid(options, "FeatureMatchingOptions");
  const Eigen::Index rows1 = descriptors1.rows();
  const Eigen::Index rows2 = descriptors2.rows();
  for (const FeatureDescriptors* descriptors : {&descriptors1, &descriptors2}) {
    if (descriptors->cols() != kSiftDescriptorDim) {
      ThrowError("MatchDescriptors: descriptors have ", descriptors->cols(), " columns, expected ",
                 kSiftDescriptorDim);
    }
  }
  std::vector<FeatureMatch> matches;
  if (rows1 == 0 || rows2 == 0) {
    return matches;
  }

  const FloatDescriptors descriptors2_float = descriptors2.cast<float>();
  std::vector<TopTwo> row_states(rows1);
  const int num_threads = NumThreads(options, rows1, rows2);
  std::vector<ColumnStates> column_states(num_threads, ColumnStates(rows2));

  // Thread t takes a contiguous, tile-aligned block of rows, so merging the
  // column states in thread order reproduces one sequential scan.
  const Eigen::Index num_row_tiles = (rows1 + kTileRows - 1) / kTileRows;
  std::vector<std::thread> threads;
  for (int t = 0; t < num_threads; ++t) {
    const Eigen::Index row_begin = std::min(rows1, num_row_tiles * t / num_threads * kTileRows);
    const Eigen::Index row_end = std::min(rows1, num_row_tiles * (t + 1) / num_threads * kTileRows);
    auto work = [&, t, row_begin, row_end]() {
      ScanRows(descriptors1, descriptors2_float, row_begin, row_end, filter, row_states.data(),
               &column_states[t]);
    };
    if (t + 1 == num_threads) {
      work();
    } else {
      threads.emplace_back(work);
    }
  }
  for (std::thread& thread : threads) {
    thread.join();
  }

  std::vector<TopTwo> col_states(rows2);
  for (Eigen::Index c = 0; c < rows2; ++c) {
    for (int t = 0; t < num_threads; ++t) {
      const ColumnStates& states = column_states[t];
      MergeLater(TopTwo{states.best[c], states.second[c], states.index[c]}, &col_states[c]);
    }
  }

  const float max_ratio = static_cast<float>(options.max_ratio);
  const float max_distance = static_cast<float>(options.max_distance);
  const std::vector<int> matches12 =
      OneWayMatches(row_states.data(), row_states.size(), max_ratio, max_distance);
  std::vector<int> matches21;
  if (options.cross_check) {
    matches21 = OneWayMatches(col_states.data(), col_states.size(), max_ratio, max_distance);
  }
  for (size_t i1 = 0; i1 < matches12.size(); ++i1) {
    const int i2 = matches12[i1];
    if (i2 < 0 || (options.cross_check && matches21[i2] != static_cast<int>(i1))) {
      continue;
    }
    matches.push_back(FeatureMatch{static_cast<point2D_t>(i1), static_cast<point2D_t>(i2)});
  }
  return matches;
}

}  // namespace anchorloc
