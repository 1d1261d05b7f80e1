// The inner loops of descriptor matching: the float GEMM of a tile of the
// similarity matrix and the scan for the two best values per row and column.
// Their own translation unit, so that it alone can be compiled for AVX-512 or
// AVX2 + FMA (see lib/features/CMakeLists.txt). Internal to lib/features.
#pragma once

#include <cstddef>

namespace anchorloc {

// Largest and second-largest similarity of one descriptor against a range of
// others, and the index of the largest (-1 while no similarity is > 0).
// Equals COLMAP's sequential scan: best is the maximum, second the maximum of
// the remaining values (so a tie gives second == best).
struct TopTwo {
  float best = 0.0f;
  float second = 0.0f;
  int index = -1;
};

// Merges the result over later indices into the result over earlier ones,
// giving what one sequential scan over both ranges would.
inline void MergeLater(const TopTwo& later, TopTwo* earlier) {
  if (later.best > earlier->best) {
    earlier->second = earlier->best > later.second ? earlier->best : later.second;
    earlier->best = later.best;
    earlier->index = later.index;
  } else if (later.best > earlier->second) {
    earlier->second = later.best;
  }
}

// out = rows1 * rows2^T for row-major float matrices rows1 (num_rows1 x dim)
// and rows2 (num_rows2 x dim); out is row-major num_rows1 x num_rows2.
void ComputeSimilarityTile(const float* rows1, std::ptrdiff_t num_rows1, const float* rows2,
                           std::ptrdiff_t num_rows2, std::ptrdiff_t dim, float* out);

// Folds a row-major num_rows x num_cols tile of similarities (rows
// row_begin..., columns col_begin...) into row_states[row_begin + r] and the
// column states col_best/col_second/col_index[col_begin + c], all indexed
// globally, as if scanned in increasing index order.
void ScanSimilarityTile(const float* tile, int num_rows, int num_cols, int row_begin, int col_begin,
                        TopTwo* row_states, float* col_best, float* col_second, int* col_index);

// The instruction set the kernels were compiled for: "AVX512", "AVX2" or
// "default".
const char* MatchingKernelsIsa();

}  // namespace anchorloc
