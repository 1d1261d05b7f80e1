#include "anchors/image_preprocessing.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include "image/png_io.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Weights of the input pixels covered by each output pixel along one axis:
// output i covers input [i * scale, (i + 1) * scale).
struct AxisWeights {
  std::vector<int> first;                  // first input index per output
  std::vector<std::vector<float>> weight;  // normalised weights from `first`
};

AxisWeights ComputeAxisWeights(int input_size, int output_size) {
  AxisWeights axis;
  const double scale = static_cast<double>(input_size) / output_size;
  for (int i = 0; i < output_size; ++i) {
    double begin = i * scale;
    double end = (i + 1) * scale;
    if (scale < 1.0) {
      // Upsampling: a unit-wide window centred on the output sample.
      const double center = (i + 0.5) * scale;
      begin = std::max(0.0, center - 0.5);
      end = std::min(static_cast<double>(input_size), center + 0.5);
    }
    const int first = std::clamp(static_cast<int>(std::floor(begin)), 0, input_size - 1);
    const int last = std::clamp(static_cast<int>(std::ceil(end)) - 1, first, input_size - 1);
    std::vector<float> weights;
    double total = 0.0;
    for (int j = first; j <= last; ++j) {
      const double overlap = std::min(end, j + 1.0) - std::max(begin, static_cast<double>(j));
      weights.push_back(static_cast<float>(std::max(overlap, 0.0)));
      total += weights.back();
    }
    if (total <= 0.0) {
      weights.assign(weights.size(), 0.0f);
      weights[0] = 1.0f;
      total = 1.0;
    }
    for (float& w : weights) w = static_cast<float>(w / total);
    axis.first.push_back(first);
    axis.weight.push_back(std::move(weights));
  }
  return axis;
}

}  // namespace

GreyImage ToGrey(const Bitmap& bitmap) {
  GreyImage grey(bitmap.width, bitmap.height);
  const size_t num_pixels = grey.pixels.size();
  if (bitmap.channels == 1) {
    for (size_t i = 0; i < num_pixels; ++i) grey.pixels[i] = bitmap.data[i] / 255.0f;
  } else {
    if (bitmap.channels < 3) ThrowError("ToGrey: unsupported channel count ", bitmap.channels);
    const int c = bitmap.channels;
    for (size_t i = 0; i < num_pixels; ++i) {
      const uint8_t* p = &bitmap.data[i * c];
      grey.pixels[i] = (0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]) / 255.0f;
    }
  }
  return grey;
}

GreyImage ResizeArea(const GreyImage& image, int width, int height) {
  if (width <= 0 || height <= 0 || image.width <= 0 || image.height <= 0) {
    ThrowError("ResizeArea: ", image.width, "x", image.height, " -> ", width, "x", height,
               ": sizes must be positive");
  }
  if (width == image.width && height == image.height) return image;
  const AxisWeights columns = ComputeAxisWeights(image.width, width);
  const AxisWeights rows = ComputeAxisWeights(image.height, height);
  // Separable: columns first (into an input-height x width buffer), then rows.
  GreyImage horizontal(width, image.height);
  for (int r = 0; r < image.height; ++r) {
    const float* in = &image.pixels[static_cast<size_t>(r) * image.width];
    for (int c = 0; c < width; ++c) {
      const std::vector<float>& w = columns.weight[c];
      const float* src = in + columns.first[c];
      float sum = 0.0f;
      for (size_t k = 0; k < w.size(); ++k) sum += w[k] * src[k];
      horizontal.At(c, r) = sum;
    }
  }
  GreyImage output(width, height);
  for (int r = 0; r < height; ++r) {
    const std::vector<float>& w = rows.weight[r];
    float* out = &output.pixels[static_cast<size_t>(r) * width];
    for (size_t k = 0; k < w.size(); ++k) {
      const float* src = &horizontal.pixels[static_cast<size_t>(rows.first[r] + k) * width];
      for (int c = 0; c < width; ++c) out[c] += w[k] * src[c];
    }
  }
  return output;
}

void NetworkInputSize(int image_width, int image_height, int image_size, int* input_width,
                      int* input_height) {
  if (image_width <= 0 || image_height <= 0 || image_size <= 0) {
    ThrowError("network input size for ", image_width, "x", image_height, " frames at image_size ",
               image_size, ": sizes must be positive");
  }
  const double scale = static_cast<double>(image_size) / std::max(image_width, image_height);
  *input_width = std::max(1, static_cast<int>(std::lround(image_width * scale)));
  *input_height = std::max(1, static_cast<int>(std::lround(image_height * scale)));
}

int EffectiveNumThreads(int num_threads) {
  if (num_threads > 0) return num_threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

std::vector<GreyImage> LoadNetworkInputs(const std::filesystem::path& image_path,
                                         const std::vector<std::string>& names, int width,
                                         int height, int num_threads,
                                         const std::function<void(size_t)>& on_loaded) {
  std::vector<GreyImage> images(names.size());
  std::atomic<size_t> next{0};
  std::atomic<size_t> done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex mutex;
  std::condition_variable progress;
  auto worker = [&]() {
    for (size_t i = next++; i < names.size() && !failed; i = next++) {
      try {
        images[i] = ResizeArea(ToGrey(ReadPng(image_path / names[i])), width, height);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failed.exchange(true)) error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        ++done;
      }
      progress.notify_one();
    }
  };
  const int count = std::min<int>(EffectiveNumThreads(num_threads),
                                  static_cast<int>(std::max<size_t>(names.size(), 1)));
  std::vector<std::thread> threads;
  for (int t = 0; t < count; ++t) threads.emplace_back(worker);
  if (on_loaded && !names.empty()) {
    std::unique_lock<std::mutex> lock(mutex);
    size_t reported = 0;
    while (reported < names.size() && !failed) {
      progress.wait(lock, [&] { return done != reported || failed; });
      if (failed) break;
      reported = done;
      lock.unlock();
      on_loaded(reported);
      lock.lock();
    }
  }
  for (std::thread& thread : threads) thread.join();
  if (error) std::rethrow_exception(error);
  return images;
}

namespace {

// Bilinear sample at (x, y), coordinates clamped to the image (edges replicated).
float SampleBilinear(const GreyImage& image, double x, double y) {
  x = std::clamp(x, 0.0, static_cast<double>(image.width - 1));
  y = std::clamp(y, 0.0, static_cast<double>(image.height - 1));
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
  const double fx = x - x0, fy = y - y0;
  return static_cast<float>((1 - fy) * ((1 - fx) * image.At(x0, y0) + fx * image.At(x1, y0)) +
                            fy * ((1 - fx) * image.At(x0, y1) + fx * image.At(x1, y1)));
}

}  // namespace

GreyImage Augment(const GreyImage& image, const Augmentation& augmentation) {
  GreyImage shifted(image.width, image.height);
  double sum = 0.0;
  const bool warp = augmentation.zoom != 1.0f || augmentation.rotation_deg != 0.0f;
  // Destination pixel -> source: undo the shift, then the rotation and zoom
  // about the centre, then the mirroring.
  const double cx = 0.5 * (image.width - 1), cy = 0.5 * (image.height - 1);
  const double angle = -augmentation.rotation_deg * M_PI / 180.0;
  const double cos_a = std::cos(angle) / augmentation.zoom;
  const double sin_a = std::sin(angle) / augmentation.zoom;
  for (int r = 0; r < image.height; ++r) {
    for (int c = 0; c < image.width; ++c) {
      if (warp) {
        const double dx = c - augmentation.shift_x - cx, dy = r - augmentation.shift_y - cy;
        double x = cx + cos_a * dx - sin_a * dy;
        double y = cy + sin_a * dx + cos_a * dy;
        if (augmentation.flip_x) x = image.width - 1 - x;
        if (augmentation.flip_y) y = image.height - 1 - y;
        shifted.At(c, r) = SampleBilinear(image, x, y);
      } else {
        int source_row = std::clamp(r - augmentation.shift_y, 0, image.height - 1);
        if (augmentation.flip_y) source_row = image.height - 1 - source_row;
        int source_column = std::clamp(c - augmentation.shift_x, 0, image.width - 1);
        if (augmentation.flip_x) source_column = image.width - 1 - source_column;
        shifted.At(c, r) = image.At(source_column, source_row);
      }
      sum += shifted.At(c, r);
    }
  }
  const float mean =
      shifted.pixels.empty() ? 0.0f : static_cast<float>(sum / shifted.pixels.size());
  for (float& value : shifted.pixels) {
    value = std::clamp(mean + augmentation.contrast * (value - mean) + augmentation.brightness,
                       0.0f, 1.0f);
  }
  return shifted;
}

}  // namespace anchorloc
