// Preparing frames for the anchor network: grey conversion, area resampling
// to the network input size, parallel loading and training augmentation.
// Torch-free.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "image/bitmap.h"

namespace anchorloc {

// A grey image, row-major floats in [0, 1].
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<float> pixels;

  GreyImage() = default;
  GreyImage(int width, int height)
      : width(width), height(height), pixels(static_cast<size_t>(width) * height, 0.0f) {}
  float& At(int column, int row) { return pixels[static_cast<size_t>(row) * width + column]; }
  float At(int column, int row) const { return pixels[static_cast<size_t>(row) * width + column]; }
};

// Grey levels / 255 of an 8-bit bitmap; RGB is weighted 0.299, 0.587, 0.114.
GreyImage ToGrey(const Bitmap& bitmap);

// Area resampling: each output pixel is the mean of the input area it covers
// (fractional pixels weighted by coverage), so downscaling does not alias.
// Throws if a size is not positive.
GreyImage ResizeArea(const GreyImage& image, int width, int height);

// Network input size for frames of image_width x image_height: the longer
// side becomes `image_size`, the shorter keeps the aspect ratio (rounded,
// at least 1). Throws if a size is not positive.
void NetworkInputSize(int image_width, int image_height, int image_size, int* input_width,
                      int* input_height);

// Reads <image_path>/<name> (PNG) for each name and resizes it to the network
// input, using up to `num_threads` threads (0 = every core); `on_loaded`, if
// set, is called from the calling thread with the count loaded so far.
// Throws naming the first file that cannot be read.
std::vector<GreyImage> LoadNetworkInputs(const std::filesystem::path& image_path,
                                         const std::vector<std::string>& names, int width,
                                         int height, int num_threads,
                                         const std::function<void(size_t)>& on_loaded = {});

// One random photometric and geometric change of a training image.
struct Augmentation {
  float brightness = 0.0f;    // added to every grey level
  float contrast = 1.0f;      // scales deviations from the image mean
  int shift_x = 0;            // content moves right by this many pixels
  int shift_y = 0;            // content moves down by this many pixels
  bool flip_x = false;        // mirror left-right (before the shift)
  bool flip_y = false;        // mirror top-bottom (before the shift)
  float zoom = 1.0f;          // magnification about the image centre (after mirroring)
  float rotation_deg = 0.0f;  // content turns clockwise on screen by this (with the zoom)
};

// Applies an augmentation: mirroring, zoom and rotation about the centre
// (bilinear; only if either differs from none), shift with edge pixels
// replicated, then contrast about the image mean and brightness, clamped to [0, 1].
GreyImage Augment(const GreyImage& image, const Augmentation& augmentation);

// Number of threads to use for a `num_threads` option (0 = every core).
int EffectiveNumThreads(int num_threads);

}  // namespace anchorloc
