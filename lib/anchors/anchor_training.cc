// AnchorDetector::Train: the training loop (Taira et al. Sec. 4: margin loss
// on hand-labelled reference frames). Kept apart from anchor_detector.cc so
// that each libtorch translation unit stays small.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <random>

#include <torch/optim/adam.h>
#include <torch/utils.h>

#include "anchors/anchor_detector.h"
#include "anchors/anchor_detector_impl.h"
#include "util/error.h"
#include "util/option_check.h"
#include "util/timer.h"

namespace anchorloc {
namespace {

constexpr int kValidationBatchSize = 64;

// Draws items in shuffled order, reshuffling after each full pass, so every
// item of a class is used equally often however small the class is.
class CyclicSampler {
 public:
  CyclicSampler(std::vector<size_t> items, std::mt19937_64* rng)
      : items_(std::move(items)), next_(items_.size()), rng_(rng) {}
  size_t Next() {
    if (next_ == items_.size()) {
      std::shuffle(items_.begin(), items_.end(), *rng_);
      next_ = 0;
    }
    return items_[next_++];
  }

 private:
  std::vector<size_t> items_;
  size_t next_;
  std::mt19937_64* rng_;
};

// Moves round(fraction * size) shuffled items (at least one when the
// fraction is positive, never all) from `items` to the returned list.
std::vector<size_t> SplitOff(double fraction, std::mt19937_64* rng, std::vector<size_t>* items) {
  std::shuffle(items->begin(), items->end(), *rng);
  size_t count = static_cast<size_t>(std::lround(fraction * items->size()));
  if (fraction > 0.0 && items->size() >= 2) count = std::max<size_t>(count, 1);
  count = std::min(count, items->empty() ? 0 : items->size() - 1);
  std::vector<size_t> taken(items->end() - count, items->end());
  items->resize(items->size() - count);
  std::sort(taken.begin(), taken.end());
  return taken;
}

std::vector<torch::Tensor> CloneState(torch::nn::Module& module) {
  std::vector<torch::Tensor> state;
  for (const torch::Tensor& tensor : module.parameters()) state.push_back(tensor.detach().clone());
  for (const torch::Tensor& tensor : module.buffers()) state.push_back(tensor.detach().clone());
  return state;
}

void RestoreState(const std::vector<torch::Tensor>& state, torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  size_t index = 0;
  for (torch::Tensor& tensor : module.parameters()) tensor.copy_(state[index++]);
  for (torch::Tensor& tensor : module.buffers()) tensor.copy_(state[index++]);
}

// Re-estimates the batch-norm running statistics of the current weights as
// exact averages over class-balanced batches of unaugmented training frames
// (at most kMaxRecalibrationFrames a class). The exponential averages kept
// during training lag behind weights that change quickly on a few hundred
// frames, which shifts every evaluation-mode score.
constexpr size_t kMaxRecalibrationFrames = 64;

void RecalibrateBatchNorm(AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                          const std::vector<size_t>& anchors, const std::vector<size_t>& others,
                          int batch_size) {
  const size_t per_class =
      std::min(kMaxRecalibrationFrames, std::max(anchors.size(), others.size()));
  const size_t half = std::max(1, batch_size / 2);
  std::vector<std::vector<size_t>> batches;
  for (size_t begin = 0; begin < per_class; begin += half) {
    std::vector<size_t>& indices = batches.emplace_back();
    for (size_t k = begin; k < std::min(per_class, begin + half); ++k) {
      indices.push_back(anchors[k % anchors.size()]);
      indices.push_back(others[k % others.size()]);
    }
  }
  ReestimateBatchNorm(impl, images, batches);
}

// Folds the current parameters into their running mean.
void AccumulateAverage(torch::nn::Module& module, std::vector<torch::Tensor>* average,
                       int64_t* count) {
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor> parameters = module.parameters();
  ++*count;
  if (average->empty()) {
    for (const torch::Tensor& parameter : parameters)
      average->push_back(parameter.detach().clone());
    return;
  }
  for (size_t i = 0; i < parameters.size(); ++i) {
    (*average)[i].add_(parameters[i].detach() - (*average)[i], 1.0 / static_cast<double>(*count));
  }
}

// Validation figures of one epoch from scores and labels.
void EvaluateValidation(const std::vector<float>& scores, const std::vector<bool>& labels,
                        double margin, AnchorEpochReport* report) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (scores.empty()) {
    report->validation_loss = report->validation_precision = report->validation_recall = nan;
    report->validation_precision_at_k = nan;
    return;
  }
  double loss_anchor = 0.0, loss_other = 0.0;
  int num_anchors = 0, num_others = 0, true_positives = 0, predicted_positives = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (labels[i]) {
      loss_anchor += std::max(0.0, margin - scores[i]);
      ++num_anchors;
    } else {
      loss_other += std::max(0.0, margin + scores[i]);
      ++num_others;
    }
    if (scores[i] > 0.0f) {
      ++predicted_positives;
      if (labels[i]) ++true_positives;
    }
  }
  // Balanced: each class weighs half whatever its size.
  report->validation_loss = 0.5 * (num_anchors > 0 ? loss_anchor / num_anchors : 0.0) +
                            0.5 * (num_others > 0 ? loss_other / num_others : 0.0);
  report->validation_precision =
      predicted_positives > 0 ? static_cast<double>(true_positives) / predicted_positives : nan;
  report->validation_recall =
      num_anchors > 0 ? static_cast<double>(true_positives) / num_anchors : nan;
  std::vector<size_t> order(scores.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return scores[a] > scores[b]; });
  int top_hits = 0;
  for (int k = 0; k < num_anchors; ++k) top_hits += labels[order[k]] ? 1 : 0;
  report->validation_precision_at_k =
      num_anchors > 0 ? static_cast<double>(top_hits) / num_anchors : nan;
}

// The labelled frames by class, each class split into training and
// validation frames (SplitOff: anchors first, then others).
struct TrainingSplit {
  std::vector<size_t> anchors;
  std::vector<size_t> others;
  std::vector<size_t> validation_anchors;
  std::vector<size_t> validation_others;
};

TrainingSplit SplitTrainingFrames(const std::vector<bool>& is_anchor, double validation_fraction,
                                  std::mt19937_64* rng) {
  TrainingSplit split;
  for (size_t i = 0; i < is_anchor.size(); ++i) {
    (is_anchor[i] ? split.anchors : split.others).push_back(i);
  }
  split.validation_anchors = SplitOff(validation_fraction, rng, &split.anchors);
  split.validation_others = SplitOff(validation_fraction, rng, &split.others);
  if (split.anchors.empty() || split.others.empty()) {
    ThrowError("anchor detector training needs labelled frames of both kinds; got ",
               split.anchors.size(), " anchor and ", split.others.size(), " other training frames");
  }
  return split;
}

// The input normalisation: mean and standard deviation (at least 1e-3) of
// the grey levels of the (unaugmented) training frames.
void SetNormalization(const std::vector<GreyImage>& images, const TrainingSplit& split,
                      AnchorDetector::Impl* impl) {
  double sum = 0.0, sum_squares = 0.0, count = 0.0;
  for (const std::vector<size_t>* set : {&split.anchors, &split.others}) {
    for (const size_t i : *set) {
      for (const float value : images[i].pixels) {
        sum += value;
        sum_squares += static_cast<double>(value) * value;
      }
      count += images[i].pixels.size();
    }
  }
  impl->mean = static_cast<float>(sum / count);
  impl->stddev = static_cast<float>(std::max(
      1e-3, std::sqrt(std::max(0.0, sum_squares / count - (sum / count) * (sum / count)))));
}

// Random augmentations within the options' bounds.
class AugmentationSampler {
 public:
  AugmentationSampler(const AnchorDetectorOptions& options, int input_width, int input_height)
      : options_(options),
        input_width_(input_width),
        input_height_(input_height),
        brightness_(-options.max_brightness, options.max_brightness),
        contrast_(1.0 - options.max_contrast, 1.0 + options.max_contrast),
        shift_x_(-static_cast<int>(options.max_shift_fraction * input_width),
                 static_cast<int>(options.max_shift_fraction * input_width)),
        shift_y_(-static_cast<int>(options.max_shift_fraction * input_height),
                 static_cast<int>(options.max_shift_fraction * input_height)),
        zoom_(1.0f, 1.0f + static_cast<float>(options.max_zoom)),
        rotation_(-static_cast<float>(options.max_rotation_deg),
                  static_cast<float>(options.max_rotation_deg)) {}

  // One augmentation of a frame of the given class. The draws come in a
  // fixed order, the optional ones only when their option is on.
  Augmentation Draw(bool anchor, std::mt19937_64* rng) {
    Augmentation augmentation;
    augmentation.brightness = brightness_(*rng);
    augmentation.contrast = contrast_(*rng);
    augmentation.shift_x = shift_x_(*rng);
    augmentation.shift_y = shift_y_(*rng);
    if (options_.random_flips) {
      augmentation.flip_x = ((*rng)() & 1) != 0;
      augmentation.flip_y = ((*rng)() & 1) != 0;
    }
    if (options_.max_zoom > 0.0) augmentation.zoom = zoom_(*rng);
    if (!anchor && options_.zoom_others_anywhere && augmentation.zoom > 1.0f) {
      // The shift that moves the magnified window's centre by up to the
      // room it has, (zoom - 1) / 2 of a side, in destination pixels.
      const float room = 0.5f * (augmentation.zoom - 1.0f);
      std::uniform_real_distribution<float> offset(-room, room);
      augmentation.shift_x += static_cast<int>(std::lround(offset(*rng) * input_width_));
      augmentation.shift_y += static_cast<int>(std::lround(offset(*rng) * input_height_));
    }
    if (options_.max_rotation_deg > 0.0) augmentation.rotation_deg = rotation_(*rng);
    return augmentation;
  }

 private:
  const AnchorDetectorOptions& options_;
  int input_width_;
  int input_height_;
  std::uniform_real_distribution<float> brightness_;
  std::uniform_real_distribution<float> contrast_;
  std::uniform_int_distribution<int> shift_x_;
  std::uniform_int_distribution<int> shift_y_;
  std::uniform_real_distribution<float> zoom_;
  std::uniform_real_distribution<float> rotation_;
};

// Stochastic weight averaging (Izmailov et al., "Averaging Weights Leads to
// Wider Optima and Better Generalization", UAI 2018): the last num_averaged
// epochs run at a constant step and the weights after each of their batches
// are averaged. Before them the step decays from learning_rate along a
// cosine (to averaging_learning_rate, or to 0 without averaging).
class LearningRateSchedule {
 public:
  explicit LearningRateSchedule(const AnchorDetectorOptions& options)
      : learning_rate_(options.learning_rate),
        num_averaged_(options.average_fraction > 0.0
                          ? std::clamp(static_cast<int>(
                                           std::lround(options.average_fraction * options.epochs)),
                                       1, options.epochs)
                          : 0),
        first_averaged_(options.epochs - num_averaged_ + 1),
        final_rate_(num_averaged_ > 0 ? options.averaging_learning_rate : 0.0) {}

  int num_averaged() const { return num_averaged_; }
  bool Averaging(int epoch) const { return epoch >= first_averaged_; }
  double Rate(int epoch) const {
    if (Averaging(epoch)) return final_rate_;
    const int num_decay_epochs = first_averaged_ - 1;
    return final_rate_ + (learning_rate_ - final_rate_) * 0.5 *
                             (1.0 + std::cos(M_PI * (epoch - 1) / num_decay_epochs));
  }

 private:
  double learning_rate_;
  int num_averaged_;
  int first_averaged_;
  double final_rate_;
};

// Training batches: batch_size / 2 anchors, the rest of batch_size other
// labelled frames, then unlabelled_per_batch unlabelled frames (if any were
// given), each augmented; labels are +1 (anchor) or -1 for the labelled ones.
class BatchSampler {
 public:
  BatchSampler(const std::vector<GreyImage>& images, const std::vector<GreyImage>& unlabelled,
               const TrainingSplit& split, const AnchorDetectorOptions& options,
               const AnchorDetector::Impl& impl, std::mt19937_64* rng)
      : images_(images),
        unlabelled_(unlabelled),
        options_(options),
        rng_(rng),
        anchors_(split.anchors, rng),
        others_(split.others, rng),
        augmentations_(options, impl.input_width, impl.input_height),
        unlabelled_per_batch_(unlabelled.empty() ? 0 : options.unlabelled_per_batch) {
    if (unlabelled_per_batch_ > 0) {
      std::vector<size_t> indices(unlabelled.size());
      std::iota(indices.begin(), indices.end(), size_t{0});
      unlabelled_sampler_.emplace(indices, rng);
    }
  }

  int anchors_per_batch() const { return options_.batch_size / 2; }
  int unlabelled_per_batch() const { return unlabelled_per_batch_; }

  void Next(std::vector<GreyImage>* batch_images, std::vector<float>* labels) {
    batch_images->clear();
    labels->clear();
    for (int k = 0; k < options_.batch_size + unlabelled_per_batch_; ++k) {
      const bool anchor = k < anchors_per_batch();
      const bool labelled = k < options_.batch_size;
      const size_t index = anchor     ? anchors_.Next()
                           : labelled ? others_.Next()
                                      : unlabelled_sampler_->Next();
      const Augmentation augmentation = augmentations_.Draw(anchor, rng_);
      batch_images->push_back(
          Augment(labelled ? images_[index] : unlabelled_[index], augmentation));
      if (labelled) labels->push_back(anchor ? 1.0f : -1.0f);
    }
  }

 private:
  const std::vector<GreyImage>& images_;
  const std::vector<GreyImage>& unlabelled_;
  const AnchorDetectorOptions& options_;
  std::mt19937_64* rng_;
  CyclicSampler anchors_;
  CyclicSampler others_;
  AugmentationSampler augmentations_;
  int unlabelled_per_batch_;
  std::optional<CyclicSampler> unlabelled_sampler_;  // drawn only when used
};

// The margin loss of a batch's scores (labelled frames first, as
// BatchSampler orders them): mean max(0, m - y s) over the labelled frames;
// with unlabelled frames, plus the non-negative PU risk (Kiryo et al.,
// "Positive-Unlabeled Learning with Non-Negative Risk Estimator", NeurIPS
// 2017): their loss as others less the prior share of anchors among them
// (estimated by the batch's anchors scored as others), never below 0.
torch::Tensor BatchLoss(const torch::Tensor& scores, const std::vector<float>& labels,
                        const AnchorDetectorOptions& options, const BatchSampler& batches) {
  const torch::Tensor target = torch::tensor(labels);
  torch::Tensor loss =
      torch::relu(options.margin - target * scores.slice(0, 0, options.batch_size)).mean();
  if (batches.unlabelled_per_batch() > 0) {
    const torch::Tensor unlabelled_as_others =
        torch::relu(options.margin + scores.slice(0, options.batch_size)).mean();
    const torch::Tensor anchors_as_others =
        torch::relu(options.margin + scores.slice(0, 0, batches.anchors_per_batch())).mean();
    loss = loss + torch::relu(unlabelled_as_others - options.unlabelled_prior * anchors_as_others);
  }
  return loss;
}

// The epoch to keep without weight averaging: the best validation
// precision@k, then the lowest validation loss (every epoch is better than
// the last without validation frames).
class BestEpoch {
 public:
  explicit BestEpoch(bool has_validation) : has_validation_(has_validation) {}
  bool Offer(const AnchorEpochReport& report) {
    // Without validation anchors precision@k is NaN: rank by the loss alone.
    const double precision =
        std::isnan(report.validation_precision_at_k) ? 0.0 : report.validation_precision_at_k;
    const double loss = report.validation_loss;
    const bool better = !has_validation_ || precision > best_precision_ ||
                        (precision == best_precision_ && loss < best_loss_);
    if (better) {
      best_precision_ = precision;
      best_loss_ = loss;
    }
    return better;
  }

 private:
  bool has_validation_;
  double best_precision_ = -1.0;
  double best_loss_ = std::numeric_limits<double>::infinity();
};

// One training run of AnchorDetector::Train on `impl`'s network.
class AnchorTrainer {
 public:
  AnchorTrainer(AnchorDetector::Impl* impl, const std::vector<GreyImage>& images,
                const std::vector<bool>& is_anchor, const std::vector<GreyImage>& unlabelled,
                const AnchorDetectorOptions& options)
      : impl_(impl),
        images_(images),
        options_(options),
        rng_(options.random_seed),
        split_(SplitTrainingFrames(is_anchor, options.validation_fraction, &rng_)),
        schedule_(options),
        batches_(images, unlabelled, split_, options, *impl, &rng_) {
    for (const std::vector<size_t>* set : {&split_.validation_anchors, &split_.validation_others}) {
      for (const size_t i : *set) {
        validation_images_.push_back(images[i]);
        validation_labels_.push_back(is_anchor[i]);
      }
    }
    SetNormalization(images, split_, impl_);
  }

  AnchorTrainingReport Run(const AnchorBatchCallback& on_batch,
                           const AnchorEpochCallback& on_epoch) {
    AnchorTrainingReport report;
    report.num_train_anchors = static_cast<int>(split_.anchors.size());
    report.num_train_others = static_cast<int>(split_.others.size());
    report.num_validation_anchors = static_cast<int>(split_.validation_anchors.size());
    report.num_validation_others = static_cast<int>(split_.validation_others.size());
    torch::nn::Module& network = *impl_->network;
    torch::optim::Adam optimizer(
        network.parameters(),
        torch::optim::AdamOptions(options_.learning_rate).weight_decay(options_.weight_decay));
    BestEpoch best(!validation_images_.empty());
    std::vector<torch::Tensor> best_state;
    for (int epoch = 1; epoch <= options_.epochs; ++epoch) {
      const Timer epoch_timer;
      AnchorEpochReport epoch_report;
      epoch_report.epoch = epoch;
      epoch_report.train_loss = TrainEpoch(epoch, &optimizer, on_batch);
      RecalibrateBatchNorm(*impl_, images_, split_.anchors, split_.others, options_.batch_size);
      Validate(&epoch_report);
      epoch_report.seconds = epoch_timer.ElapsedSeconds();
      report.epochs.push_back(epoch_report);
      if (schedule_.num_averaged() == 0 && best.Offer(epoch_report)) {
        report.best_epoch = epoch;
        if (epoch < options_.epochs) {
          best_state = CloneState(network);
        } else {
          best_state.clear();  // the current weights are the best
        }
      }
      if (on_epoch) on_epoch(epoch_report);
    }
    if (schedule_.num_averaged() > 0) {
      UseAveragedWeights(&report);
    } else if (!best_state.empty()) {
      RestoreState(best_state, network);
    }
    network.eval();
    return report;
  }

 private:
  // One pass of num_batches batches at the schedule's rate; returns the mean
  // batch loss. While averaging, the weights after each batch join the mean.
  double TrainEpoch(int epoch, torch::optim::Adam* optimizer, const AnchorBatchCallback& on_batch) {
    for (auto& group : optimizer->param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(schedule_.Rate(epoch));
    }
    torch::nn::Module& network = *impl_->network;
    network.train();
    const int num_train = static_cast<int>(split_.anchors.size() + split_.others.size());
    const int num_batches =
        std::max(1, (num_train + options_.batch_size - 1) / options_.batch_size);
    std::vector<GreyImage> batch_images;
    std::vector<float> labels;
    double loss_sum = 0.0;
    for (int batch = 0; batch < num_batches; ++batch) {
      batches_.Next(&batch_images, &labels);
      const torch::Tensor scores =
          impl_->network->forward(MakeInputBatch(*impl_, batch_images, {}));
      torch::Tensor loss = BatchLoss(scores, labels, options_, batches_);
      optimizer->zero_grad();
      loss.backward();
      optimizer->step();
      loss_sum += loss.item<double>();
      if (schedule_.Averaging(epoch)) AccumulateAverage(network, &average_, &num_snapshots_);
      if (on_batch) on_batch(epoch, batch + 1, num_batches, loss_sum / (batch + 1));
    }
    return loss_sum / num_batches;
  }

  void Validate(AnchorEpochReport* report) {
    EvaluateValidation(ScoreImages(*impl_, validation_images_, kValidationBatchSize),
                       validation_labels_, options_.margin, report);
  }

  // Loads the averaged weights, recalibrates batch norm and validates them.
  void UseAveragedWeights(AnchorTrainingReport* report) {
    const Timer average_timer;
    {
      torch::NoGradGuard no_grad;
      size_t index = 0;
      for (torch::Tensor& parameter : impl_->network->parameters()) {
        parameter.copy_(average_[index++]);
      }
    }
    RecalibrateBatchNorm(*impl_, images_, split_.anchors, split_.others, options_.batch_size);
    report->num_averaged_epochs = schedule_.num_averaged();
    report->averaged.epoch = 0;
    report->averaged.train_loss = std::numeric_limits<double>::quiet_NaN();
    Validate(&report->averaged);
    report->averaged.seconds = average_timer.ElapsedSeconds();
  }

  AnchorDetector::Impl* impl_;
  const std::vector<GreyImage>& images_;
  const AnchorDetectorOptions& options_;
  std::mt19937_64 rng_;
  TrainingSplit split_;
  LearningRateSchedule schedule_;
  BatchSampler batches_;  // draws nothing until Next
  std::vector<GreyImage> validation_images_;
  std::vector<bool> validation_labels_;
  std::vector<torch::Tensor> average_;  // running mean of the parameters
  int64_t num_snapshots_ = 0;
};

}  // namespace

AnchorTrainingReport AnchorDetector::Train(const std::vector<GreyImage>& images,
                                           const std::vector<bool>& is_anchor,
                                           const AnchorDetectorOptions& options,
                                           const AnchorBatchCallback& on_batch,
                                           const AnchorEpochCallback& on_epoch) {
  return Train(images, is_anchor, {}, options, on_batch, on_epoch);
}

AnchorTrainingReport AnchorDetector::Train(const std::vector<GreyImage>& images,
                                           const std::vector<bool>& is_anchor,
                                           const std::vector<GreyImage>& unlabelled,
                                           const AnchorDetectorOptions& options,
                                           const AnchorBatchCallback& on_batch,
                                           const AnchorEpochCallback& on_epoch) {
  ThrowIfInvalid(options, "AnchorDetector options (anchor detector training)");
  if (images.size() != is_anchor.size()) {
    ThrowError("anchor detector training: ", images.size(), " images but ", is_anchor.size(),
               " labels");
  }
  RequireInputSize(*impl_, images, "anchor detector training");
  RequireInputSize(*impl_, unlabelled, "anchor detector training, unlabelled frames");
  const Timer timer;
  SetTorchThreads(options.num_threads);
  AnchorTrainingReport report =
      AnchorTrainer(impl_.get(), images, is_anchor, unlabelled, options).Run(on_batch, on_epoch);
  report.seconds = timer.ElapsedSeconds();
  return report;
}

}  // namespace anchorloc
