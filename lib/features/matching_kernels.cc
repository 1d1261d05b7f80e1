// This file may be compiled with -mavx2 -mfma (-mavx512f) while the rest of
// the project is not, and Eigen's inline functions and template
// instantiations from here would then differ from the other translation
// units' under the same names: with AVX-512, Eigen allocates heap blocks with
// its own 64-byte aligned allocator (EIGEN_DEFAULT_ALIGN_BYTES follows the
// instruction set whatever EIGEN_MAX_ALIGN_BYTES says), elsewhere with
// malloc. The linker keeps one copy of each, so a block could be allocated by
// one and freed by the other (AddressSanitizer caught such a free). Eigen's
// namespace is therefore renamed here: nothing is shared, and the interface
// passes raw pointers only. Capping the static alignment at 16 bytes keeps
// this file's objects as the others lay theirs out (Eigen then uses
// unaligned AVX loads). CMake enables the flags only if the build host runs
// them.
#define Eigen anchorloc_matching_kernels_eigen
#define EIGEN_MAX_ALIGN_BYTES 16
#define EIGEN_MAX_STATIC_ALIGN_BYTES 16

#include "features/matching_kernels.h"

#include <algorithm>

// GCC 12 warns falsely (its bug 105593) inside its own AVX-512 intrinsics
// headers, which Eigen includes here first.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#pragma GCC diagnostic pop

namespace anchorloc {
namespace {

// Independent accumulators (columns or lanes) per inner loop, a multiple of
// the SIMD width so that the compiler vectorizes the loops.
constexpr int kLanes = 16;

// One step of the sequential two-best scan, branch-free.
inline void Update(float value, int value_index, float* best, float* second, int* index) {
  *second = std::max(*second, std::min(*best, value));
  *index = value > *best ? value_index : *index;
  *best = std::max(*best, value);
}

}  // namespace

void ComputeSimilarityTile(const float* rows1, std::ptrdiff_t num_rows1, const float* rows2,
                           std::ptrdiff_t num_rows2, std::ptrdiff_t dim, float* out) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Map<const RowMajor> matrix1(rows1, num_rows1, dim);
  const Eigen::Map<const RowMajor> matrix2(rows2, num_rows2, dim);
  Eigen::Map<RowMajor> result(out, num_rows1, num_rows2);
  result.noalias() = matrix1 * matrix2.transpose();
}

void ScanSimilarityTile(const float* tile, int num_rows, int num_cols, int row_begin, int col_begin,
                        TopTwo* row_states, float* col_best, float* col_second, int* col_index) {
  // Rows: kLanes interleaved accumulators per row, merged at the end. The
  // lanes' order does not change best or second, and the index matters only
  // when best is unique (a tie fails the ratio test), where it is the same.
  for (int r = 0; r < num_rows; ++r) {
    const float* values = tile + static_cast<std::ptrdiff_t>(r) * num_cols;
    float best[kLanes] = {};
    float second[kLanes] = {};
    int index[kLanes];
    std::fill(index, index + kLanes, -1);
    int c = 0;
    for (; c + kLanes <= num_cols; c += kLanes) {
      for (int l = 0; l < kLanes; ++l) {
        Update(values[c + l], c + l, &best[l], &second[l], &index[l]);
      }
    }
    TopTwo result;
    for (int l = 0; l < kLanes; ++l) {
      MergeLater(TopTwo{best[l], second[l], index[l]}, &result);
    }
    for (; c < num_cols; ++c) {
      MergeLater(TopTwo{values[c], 0.0f, values[c] > 0.0f ? c : -1}, &result);
    }
    if (result.index >= 0) {
      result.index += col_begin;
    }
    MergeLater(result, &row_states[row_begin + r]);
  }

  // Columns: kLanes columns at a time down all rows, in registers.
  for (int c0 = 0; c0 < num_cols; c0 += kLanes) {
    const int width = std::min(kLanes, num_cols - c0);
    float best[kLanes];
    float second[kLanes];
    int index[kLanes];
    for (int l = 0; l < width; ++l) {
      best[l] = col_best[col_begin + c0 + l];
      second[l] = col_second[col_begin + c0 + l];
      index[l] = col_index[col_begin + c0 + l];
    }
    if (width == kLanes) {
      for (int r = 0; r < num_rows; ++r) {
        const float* values = tile + static_cast<std::ptrdiff_t>(r) * num_cols + c0;
        for (int l = 0; l < kLanes; ++l) {
          Update(values[l], row_begin + r, &best[l], &second[l], &index[l]);
        }
      }
    } else {
      for (int r = 0; r < num_rows; ++r) {
        const float* values = tile + static_cast<std::ptrdiff_t>(r) * num_cols + c0;
        for (int l = 0; l < width; ++l) {
          Update(values[l], row_begin + r, &best[l], &second[l], &index[l]);
        }
      }
    }
    for (int l = 0; l < width; ++l) {
      col_best[col_begin + c0 + l] = best[l];
      col_second[col_begin + c0 + l] = second[l];
      col_index[col_begin + c0 + l] = index[l];
    }
  }
}

const char* MatchingKernelsIsa() {
#if defined(__AVX512F__)
  return "AVX512";
#elif defined(__AVX2__) && defined(__FMA__)
  return "AVX2";
#else
  return "default";
#endif
}

}  // namespace anchorloc
