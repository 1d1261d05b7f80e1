// An 8-bit raster image (grey or RGB) in memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace anchorloc {

// Row-major 8-bit pixels, channels interleaved; pixel (c, r) covers
// [c, c + 1) x [r, r + 1) in COLMAP's pixel convention.
struct Bitmap {
  int width = 0;
  int height = 0;
  int channels = 1;  // 1 = grey, 3 = RGB
  std::vector<uint8_t> data;

  Bitmap() = default;
  Bitmap(int width, int height, int channels)
      : width(width),
        height(height),
        channels(channels),
        data(static_cast<size_t>(width) * height * channels, 0) {}

  uint8_t& At(int column, int row, int channel = 0) {
    return data[(static_cast<size_t>(row) * width + column) * channels + channel];
  }
  uint8_t At(int column, int row, int channel = 0) const {
    return data[(static_cast<size_t>(row) * width + column) * channels + channel];
  }
};

}  // namespace anchorloc
