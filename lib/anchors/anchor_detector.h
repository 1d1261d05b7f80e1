// The CNN anchor detector of Taira et al. (Sec. 4, "CNN anchor detector"): a
// ResNet18 cut after conv3_x scoring how likely a frame sees the insert
// point, trained from scratch on hand-labelled reference frames with a margin
// loss. Torch-free interface; libtorch stays in lib/anchors/*.cc.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "anchors/image_preprocessing.h"

namespace anchorloc {

// Fewest frames batch-norm adaptation runs on (one batch).
inline constexpr int kMinBatchNormAdaptationFrames = 32;

// Training and scoring settings; CLI section "AnchorDetector".
struct AnchorDetectorOptions {
  // Longer side of the network input in pixels; the shorter side keeps the
  // frames' aspect ratio (128 -> 128 x 96 for 4:3 frames).
  int image_size = 128;
  // Passes over the training frames (20: with 16 unlabelled frames a batch,
  // training on the default preset stays under 10 minutes on two cores).
  int epochs = 20;
  // Frames per training batch, half anchors and half others.
  int batch_size = 32;
  // Adam step size at the first epoch (cosine decay to 0 at the last, or to
  // averaging_learning_rate where averaging starts).
  double learning_rate = 2e-3;
  // Fraction of the epochs, at the end, whose weights are averaged (stochastic
  // weight averaging) at the constant step averaging_learning_rate; the model
  // is that average. 0 = no averaging: keep the best epoch's weights.
  double average_fraction = 0.34;
  double averaging_learning_rate = 5e-4;
  // Adam L2 weight decay.
  double weight_decay = 1e-4;
  // Hinge margin m of the loss max(0, m - y s), y = +1 anchor / -1 other.
  double margin = 1.0;
  // Fraction of each class held out for validation (0 = none).
  double validation_fraction = 0.2;
  // Augmentation: brightness offset uniform in [-b, b] (grey levels in [0, 1]).
  double max_brightness = 0.1;
  // Augmentation: contrast factor uniform in [1 - c, 1 + c].
  double max_contrast = 0.2;
  // Augmentation: shift uniform in +-(fraction x side) pixels on each axis.
  double max_shift_fraction = 0.06;
  // Augmentation: mirror left-right and top-bottom, each with probability 0.5.
  // A mirrored view is not one the borescope can take, but on the cross-pass
  // validation (train on db1, rank db2; docs/anchor_detect.md) flips ranked
  // 30/32 anchors right against 24/32 without them.
  bool random_flips = true;
  // Augmentation: magnification uniform in [1, 1 + z] about the centre (0 =
  // none), and rotation uniform in +-r degrees (0 = none): the query may see
  // the insert point nearer or turned.
  double max_zoom = 0.0;
  double max_rotation_deg = 0.0;
  // With max_zoom: magnify the other (not anchor) frames about a uniformly
  // drawn point whose window stays inside the frame, not about the centre. A
  // part of a frame that misses the insert point misses it too, so these are
  // sound negatives: close-ups of what the reference passes only see from afar.
  bool zoom_others_anywhere = false;
  // With unlabelled frames (the video to localize; Train's `unlabelled`):
  // this many join every batch (0 = none), scored with the non-negative
  // positive-unlabelled risk of Kiryo et al., "Positive-Unlabeled Learning
  // with Non-Negative Risk Estimator", NIPS 2017: they count as others, less
  // unlabelled_prior times the batch's anchors counted as others, clamped at
  // 0. unlabelled_prior is the share of anchors among them (a fraction).
  int unlabelled_per_batch = 16;
  double unlabelled_prior = 0.05;
  // Seeds the weights, the validation split, batches and augmentation.
  uint64_t random_seed = 1;
  // CPU threads for libtorch and image loading (0 = every core).
  int num_threads = 0;
  // predict: frames kept as anchors, the highest scores (paper: 32).
  int num_anchors = 32;
  // predict: before scoring, re-estimate the batch-norm statistics on up to
  // this many evenly spaced frames of the list (AdaptBatchNorm; 0 = off, keep
  // the training frames' statistics; else at least
  // kMinBatchNormAdaptationFrames). Shorter lists keep the training statistics.
  int adapt_batch_norm_frames = 128;
  // predict: a frame's anchor rank is its best score within this many frames
  // before or after it in the list (the video, in time order; ties by its own
  // score; 0 = its own score). A frame next to a clear view of the insert
  // point sees it too, as the probe moves little from frame to frame.
  int temporal_support_radius = 2;
  bool Check() const;
};

// The frames batch-norm adaptation runs on, as indices among num_frames:
// options.adapt_batch_norm_frames of them evenly spaced (all if fewer); none
// if adaptation is off or there are fewer than kMinBatchNormAdaptationFrames.
std::vector<size_t> BatchNormAdaptationFrames(size_t num_frames,
                                              const AnchorDetectorOptions& options);

// Figures of one training epoch.
struct AnchorEpochReport {
  int epoch = 0;                      // 1-based
  double train_loss = 0.0;            // mean loss over the epoch's batches (hinge, + PU term)
  double validation_loss = 0.0;       // class-balanced hinge loss (NaN without validation)
  double validation_precision = 0.0;  // of frames scored > 0 (NaN if none or no validation)
  double validation_recall = 0.0;     // anchors scored > 0 / anchors
  // Precision of the k best-scored validation frames, k = validation anchors.
  double validation_precision_at_k = 0.0;
  double seconds = 0.0;
};

// Summary of a training run.
struct AnchorTrainingReport {
  int num_train_anchors = 0;
  int num_train_others = 0;
  int num_validation_anchors = 0;
  int num_validation_others = 0;
  std::vector<AnchorEpochReport> epochs;
  // Without averaging: the epoch whose weights were kept, best validation
  // precision@k, then lowest validation loss (the last without validation).
  int best_epoch = 0;
  // With averaging: how many final epochs were averaged (else 0), and the
  // validation figures of the averaged weights (epoch 0, no training loss).
  int num_averaged_epochs = 0;
  AnchorEpochReport averaged;
  double seconds = 0.0;
};

// Called after every training batch with (epoch, batch, num_batches,
// running mean loss of the epoch); and after every epoch.
using AnchorBatchCallback = std::function<void(int, int, int, double)>;
using AnchorEpochCallback = std::function<void(const AnchorEpochReport&)>;

// The network with its input size and normalisation (what the model file holds).
class AnchorDetector {
 public:
  // An untrained network for input_width x input_height inputs, weights drawn
  // with `seed` (this seeds libtorch's global generator).
  AnchorDetector(int input_width, int input_height, uint64_t seed);
  ~AnchorDetector();
  AnchorDetector(AnchorDetector&&) noexcept;
  AnchorDetector& operator=(AnchorDetector&&) noexcept;

  // Reads a model file written by Save; throws naming the file if it is not one.
  static AnchorDetector Load(const std::filesystem::path& path);

  // Writes the weights, input size and normalisation to `path` (through a
  // temporary file renamed into place). Throws on a write error.
  void Save(const std::filesystem::path& path) const;

  // Trains on images at the input size (see LoadNetworkInputs) with their
  // labels: fixed-seed stratified validation split, class-balanced batches,
  // augmentation, Adam with cosine decay, weight averaging over the last
  // epochs (or the best epoch's weights); sets the normalisation from the
  // training frames. Throws if the sizes
  // disagree, the options are invalid or a class has no training frame.
  AnchorTrainingReport Train(const std::vector<GreyImage>& images,
                             const std::vector<bool>& is_anchor,
                             const AnchorDetectorOptions& options,
                             const AnchorBatchCallback& on_batch = {},
                             const AnchorEpochCallback& on_epoch = {});

  // The same, with frames without labels (at the input size; none = the
  // above): options.unlabelled_per_batch of them join every batch under the
  // positive-unlabelled risk (AnchorDetectorOptions). Training on the video
  // to localize shows the network its views, which the labelled reference
  // frames may lack. Throws as above, or if an unlabelled frame is not at the
  // input size.
  AnchorTrainingReport Train(const std::vector<GreyImage>& images,
                             const std::vector<bool>& is_anchor,
                             const std::vector<GreyImage>& unlabelled,
                             const AnchorDetectorOptions& options,
                             const AnchorBatchCallback& on_batch = {},
                             const AnchorEpochCallback& on_epoch = {});

  // Anchor score of each image (resized to the input size if it differs);
  // deterministic for a given thread count. Throws if an image is empty.
  std::vector<float> Score(const std::vector<GreyImage>& images, int num_threads = 0) const;

  // Re-estimates every batch-norm layer's statistics from `images` (at the
  // input size; shuffled with `seed` into batches of 32, cumulative average),
  // leaving the weights as they are: adapts the network to the frames it will
  // score (Li et al., "Revisiting Batch Normalization For Practical Domain
  // Adaptation", 2016). Throws if there are fewer than two images or one is
  // not at the input size.
  void AdaptBatchNorm(const std::vector<GreyImage>& images, uint64_t seed, int num_threads = 0);

  int input_width() const;
  int input_height() const;
  // Grey-level normalisation applied before the network: (x - mean) / stddev.
  float normalization_mean() const;
  float normalization_stddev() const;

  // (name, number of values) of every trainable parameter tensor, in the
  // network's registration order (torchvision names, e.g. "layer2.0.conv1.weight").
  std::vector<std::pair<std::string, int64_t>> ParameterCounts() const;
  // Total number of trainable values.
  int64_t NumParameters() const;

  struct Impl;

 private:
  explicit AnchorDetector(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace anchorloc
