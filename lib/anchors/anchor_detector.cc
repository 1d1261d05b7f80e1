#include "anchors/anchor_detector.h"

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <system_error>

#include <ATen/Parallel.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/utils.h>

#include "anchors/anchor_detector_impl.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace fs = std::filesystem;

std::vector<size_t> BatchNormAdaptationFrames(size_t num_frames,
                                              const AnchorDetectorOptions& options) {
  if (options.adapt_batch_norm_frames <= 0 ||
      num_frames < static_cast<size_t>(kMinBatchNormAdaptationFrames)) {
    return {};
  }
  const size_t count = std::min(num_frames, static_cast<size_t>(options.adapt_batch_norm_frames));
  std::vector<size_t> frames;
  for (size_t k = 0; k < count; ++k) frames.push_back(k * num_frames / count);
  return frames;
}
namespace {

// Identifies our model files (and their layout version) inside the archive.
constexpr const char* kFormatKey = "anchorloc_format";
constexpr const char* kFormatName = "anchorloc-anchor-detector-1";
constexpr int kScoreBatchSize = 64;

std::map<std::string, std::vector<int64_t>> TensorShapes(torch::nn::Module& module) {
  std::map<std::string, std::vector<int64_t>> shapes;
  for (const auto& item : module.named_parameters())
    shapes[item.key()] = item.value().sizes().vec();
  for (const auto& item : module.named_buffers()) shapes[item.key()] = item.value().sizes().vec();
  return shapes;
}

}  // namespace

bool AnchorDetectorOptions::Check() const {
  CHECK_OPTION_GE(image_size, 16);
  CHECK_OPTION_GE(epochs, 1);
  CHECK_OPTION_GE(batch_size, 2);
  CHECK_OPTION_GT(learning_rate, 0.0);
  CHECK_OPTION_GE(weight_decay, 0.0);
  CHECK_OPTION_GE(average_fraction, 0.0);
  CHECK_OPTION_LE(average_fraction, 1.0);
  CHECK_OPTION_GT(averaging_learning_rate, 0.0);
  CHECK_OPTION_GT(margin, 0.0);
  CHECK_OPTION_GE(validation_fraction, 0.0);
  CHECK_OPTION_LT(validation_fraction, 1.0);
  CHECK_OPTION_GE(max_brightness, 0.0);
  CHECK_OPTION_GE(max_contrast, 0.0);
  CHECK_OPTION_LT(max_contrast, 1.0);
  CHECK_OPTION_GE(max_shift_fraction, 0.0);
  CHECK_OPTION_LT(max_shift_fraction, 0.5);
  CHECK_OPTION_GE(max_zoom, 0.0);
  CHECK_OPTION_LE(max_zoom, 3.0);
  CHECK_OPTION_GE(max_rotation_deg, 0.0);
  CHECK_OPTION_LE(max_rotation_deg, 180.0);
  CHECK_OPTION_GE(unlabelled_per_batch, 0);
  CHECK_OPTION_GE(unlabelled_prior, 0.0);
  CHECK_OPTION_LT(unlabelled_prior, 1.0);
  CHECK_OPTION_GE(temporal_support_radius, 0);
  CHECK_OPTION_GE(num_threads, 0);
  CHECK_OPTION_GE(num_anchors, 1);
  CHECK_OPTION(
      adapt_batch_norm_frames == 0 || adapt_batch_norm_frames >= kMinBatchNormAdaptationFrames,
      adapt_batch_norm_frames, "be 0 or >= " + std::to_string(kMinBatchNormAdaptationFrames));
  return true;
}

void SetTorchThreads(int num_threads) { at::set_num_threads(EffectiveNumThreads(num_threads)); }

torch::Tensor MakeInputBatch(const AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                             const std::vector<size_t>& indices) {
  const int64_t count =
      indices.empty() ? static_cast<int64_t>(images.size()) : static_cast<int64_t>(indices.size());
  const int64_t num_pixels = static_cast<int64_t>(impl.input_width) * impl.input_height;
  torch::Tensor batch = torch::empty({count, 1, impl.input_height, impl.input_width});
  float* data = batch.data_ptr<float>();
  const float scale = 1.0f / impl.stddev;
  for (int64_t n = 0; n < count; ++n) {
    const GreyImage& image = images[indices.empty() ? n : indices[n]];
    CHECK_EQ(image.width, impl.input_width);
    CHECK_EQ(image.height, impl.input_height);
    float* out = data + n * num_pixels;
    for (int64_t i = 0; i < num_pixels; ++i) out[i] = (image.pixels[i] - impl.mean) * scale;
  }
  // ResNet takes three channels; the grey frame is fed to all of them.
  // Channels-last (NHWC) is the layout oneDNN's convolutions run fastest on.
  return batch.expand({count, 3, impl.input_height, impl.input_width})
      .contiguous(at::MemoryFormat::ChannelsLast);
}

std::vector<float> ScoreImages(AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                               int batch_size) {
  c10::InferenceMode inference;
  impl.network->eval();
  std::vector<float> scores;
  scores.reserve(images.size());
  for (size_t begin = 0; begin < images.size(); begin += batch_size) {
    std::vector<size_t> indices;
    for (size_t i = begin; i < std::min(images.size(), begin + batch_size); ++i) {
      indices.push_back(i);
    }
    const torch::Tensor output = impl.network->forward(MakeInputBatch(impl, images, indices));
    const torch::Tensor values = output.contiguous();
    const float* data = values.data_ptr<float>();
    scores.insert(scores.end(), data, data + values.numel());
  }
  return scores;
}

void RequireInputSize(const AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                      const char* what) {
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].width != impl.input_width || images[i].height != impl.input_height) {
      ThrowError(what, ": image ", i, " is ", images[i].width, "x", images[i].height,
                 ", the network input is ", impl.input_width, "x", impl.input_height);
    }
  }
}

void ReestimateBatchNorm(AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                         const std::vector<std::vector<size_t>>& batches) {
  torch::NoGradGuard no_grad;
  std::vector<torch::nn::BatchNorm2dImpl*> norms;
  for (const auto& module : impl.network->modules(/*include_self=*/false)) {
    if (auto* norm = module->as<torch::nn::BatchNorm2d>()) norms.push_back(norm);
  }
  std::vector<c10::optional<double>> momenta;
  for (auto* norm : norms) {
    momenta.push_back(norm->options.momentum());
    norm->options.momentum(c10::nullopt);  // cumulative average
    norm->reset_running_stats();
  }
  impl.network->train();
  for (const std::vector<size_t>& indices : batches) {
    impl.network->forward(MakeInputBatch(impl, images, indices));
  }
  for (size_t i = 0; i < norms.size(); ++i) norms[i]->options.momentum(momenta[i]);
  impl.network->eval();
}

AnchorDetector::AnchorDetector(int input_width, int input_height, uint64_t seed) {
  if (input_width < 16 || input_height < 16) {
    ThrowError("anchor detector input ", input_width, "x", input_height,
               " is too small (each side must be at least 16 pixels)");
  }
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>();
  impl_->input_width = input_width;
  impl_->input_height = input_height;
}

AnchorDetector::AnchorDetector(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
AnchorDetector::~AnchorDetector() = default;
AnchorDetector::AnchorDetector(AnchorDetector&&) noexcept = default;
AnchorDetector& AnchorDetector::operator=(AnchorDetector&&) noexcept = default;

int AnchorDetector::input_width() const { return impl_->input_width; }
int AnchorDetector::input_height() const { return impl_->input_height; }
float AnchorDetector::normalization_mean() const { return impl_->mean; }
float AnchorDetector::normalization_stddev() const { return impl_->stddev; }

std::vector<std::pair<std::string, int64_t>> AnchorDetector::ParameterCounts() const {
  std::vector<std::pair<std::string, int64_t>> counts;
  for (const auto& item : impl_->network->named_parameters(/*recurse=*/true)) {
    counts.emplace_back(item.key(), item.value().numel());
  }
  return counts;
}

int64_t AnchorDetector::NumParameters() const {
  int64_t total = 0;
  for (const auto& [name, count] : ParameterCounts()) total += count;
  return total;
}

void AnchorDetector::Save(const fs::path& path) const {
  torch::serialize::OutputArchive archive;
  archive.write(kFormatKey, c10::IValue(std::string(kFormatName)));
  archive.write("input_size",
                torch::tensor({int64_t{impl_->input_width}, int64_t{impl_->input_height}}));
  archive.write("normalization", torch::tensor({impl_->mean, impl_->stddev}));
  torch::serialize::OutputArchive network_archive;
  impl_->network->save(network_archive);
  archive.write("network", network_archive);

  fs::path temp_path = path;
  temp_path += ".tmp-" + std::to_string(::getpid());
  try {
    archive.save_to(temp_path.string());
  } catch (const c10::Error& error) {
    std::error_code ec;
    fs::remove(temp_path, ec);
    ThrowError("anchor model ", path.string(), ": cannot write: ", error.what_without_backtrace());
  }
  std::error_code ec;
  fs::rename(temp_path, path, ec);
  if (ec) {
    fs::remove(temp_path, ec);
    ThrowError("anchor model ", path.string(), ": cannot rename the temporary file into place");
  }
}

AnchorDetector AnchorDetector::Load(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    ThrowError("anchor model ", path.string(), " does not exist or is not a file");
  }
  auto impl = std::make_unique<Impl>();
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path.string());
    c10::IValue format;
    if (!archive.try_read(kFormatKey, format) || !format.isString() ||
        format.toStringRef() != kFormatName) {
      ThrowError("anchor model ", path.string(), ": not an anchor_detect model (no '", kFormatName,
                 "' tag)");
    }
    torch::Tensor input_size;
    torch::Tensor normalization;
    archive.read("input_size", input_size);
    archive.read("normalization", normalization);
    if (input_size.numel() != 2 || normalization.numel() != 2) {
      ThrowError("anchor model ", path.string(), ": malformed input_size or normalization");
    }
    impl->input_width = static_cast<int>(input_size[0].item<int64_t>());
    impl->input_height = static_cast<int>(input_size[1].item<int64_t>());
    impl->mean = normalization[0].item<float>();
    impl->stddev = normalization[1].item<float>();
    if (impl->input_width < 16 || impl->input_height < 16 || !(impl->stddev > 0.0f) ||
        !std::isfinite(impl->mean)) {
      ThrowError("anchor model ", path.string(), ": invalid input size ", impl->input_width, "x",
                 impl->input_height, " or normalization (", impl->mean, ", ", impl->stddev, ")");
    }
    // InputArchive replaces tensors whatever their shape: compare with the
    // shapes of a freshly built network.
    const auto expected = TensorShapes(*impl->network);
    torch::serialize::InputArchive network_archive;
    archive.read("network", network_archive);
    impl->network->load(network_archive);
    const auto loaded = TensorShapes(*impl->network);
    for (const auto& [name, shape] : expected) {
      if (loaded.at(name) != shape) {
        ThrowError("anchor model ", path.string(), ": tensor '", name,
                   "' has the wrong shape for the truncated ResNet18");
      }
    }
  } catch (const c10::Error& error) {
    ThrowError("anchor model ", path.string(), ": cannot read: ", error.what_without_backtrace());
  }
  impl->network->eval();
  return AnchorDetector(std::move(impl));
}

std::vector<float> AnchorDetector::Score(const std::vector<GreyImage>& images,
                                         int num_threads) const {
  SetTorchThreads(num_threads);
  std::vector<GreyImage> resized;
  const std::vector<GreyImage>* inputs = &images;
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].width <= 0 || images[i].height <= 0) ThrowError("Score: image ", i, " is empty");
    if (images[i].width != impl_->input_width || images[i].height != impl_->input_height) {
      if (resized.empty()) resized = images;
      resized[i] = ResizeArea(images[i], impl_->input_width, impl_->input_height);
      inputs = &resized;
    }
  }
  return ScoreImages(*impl_, *inputs, kScoreBatchSize);
}

void AnchorDetector::AdaptBatchNorm(const std::vector<GreyImage>& images, uint64_t seed,
                                    int num_threads) {
  if (images.size() < 2) {
    ThrowError("AdaptBatchNorm: ", images.size(), " images; batch statistics need at least two");
  }
  RequireInputSize(*impl_, images, "AdaptBatchNorm");
  SetTorchThreads(num_threads);
  // Shuffled, so that a batch is not a run of near-identical video frames
  // (whose spread would understate the statistics' variance).
  std::vector<size_t> order(images.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  constexpr size_t kBatchSize = 32;
  std::vector<std::vector<size_t>> batches;
  for (size_t begin = 0; begin < order.size(); begin += kBatchSize) {
    const size_t end = std::min(order.size(), begin + kBatchSize);
    if (end - begin < 2) break;  // a one-frame batch has no spread
    batches.emplace_back(order.begin() + begin, order.begin() + end);
  }
  ReestimateBatchNorm(*impl_, images, batches);
}

}  // namespace anchorloc
