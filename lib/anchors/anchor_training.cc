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
  if (!options.Check()) ThrowError("anchor detector training: invalid AnchorDetector options");
  if (images.size() != is_anchor.size()) {
    ThrowError("anchor detector training: ", images.size(), " images but ", is_anchor.size(),
               " labels");
  }
  RequireInputSize(*impl_, images, "anchor detector training");
  RequireInputSize(*impl_, unlabelled, "anchor detector training, unlabelled frames");
  const Timer timer;
  SetTorchThreads(options.num_threads);
  std::mt19937_64 rng(options.random_seed);

  std::vector<size_t> anchors, others;
  for (size_t i = 0; i < images.size(); ++i) (is_anchor[i] ? anchors : others).push_back(i);
  const std::vector<size_t> validation_anchors =
      SplitOff(options.validation_fraction, &rng, &anchors);
  const std::vector<size_t> validation_others =
      SplitOff(options.validation_fraction, &rng, &others);
  if (anchors.empty() || others.empty()) {
    ThrowError("anchor detector training needs labelled frames of both kinds; got ", anchors.size(),
               " anchor and ", others.size(), " other training frames");
  }
  AnchorTrainingReport report;
  report.num_train_anchors = static_cast<int>(anchors.size());
  report.num_train_others = static_cast<int>(others.size());
  report.num_validation_anchors = static_cast<int>(validation_anchors.size());
  report.num_validation_others = static_cast<int>(validation_others.size());

  // Normalisation from the (unaugmented) training frames.
  double sum = 0.0, sum_squares = 0.0, count = 0.0;
  for (const std::vector<size_t>* set : {&anchors, &others}) {
    for (const size_t i : *set) {
      for (const float value : images[i].pixels) {
        sum += value;
        sum_squares += static_cast<double>(value) * value;
      }
      count += images[i].pixels.size();
    }
  }
  impl_->mean = static_cast<float>(sum / count);
  impl_->stddev = static_cast<float>(std::max(
      1e-3, std::sqrt(std::max(0.0, sum_squares / count - (sum / count) * (sum / count)))));

  std::vector<GreyImage> validation_images;
  std::vector<bool> validation_labels;
  for (const std::vector<size_t>* set : {&validation_anchors, &validation_others}) {
    for (const size_t i : *set) {
      validation_images.push_back(images[i]);
      validation_labels.push_back(is_anchor[i]);
    }
  }

  torch::nn::Module& network = *impl_->network;
  torch::optim::Adam optimizer(
      network.parameters(),
      torch::optim::AdamOptions(options.learning_rate).weight_decay(options.weight_decay));
  const int num_train = static_cast<int>(anchors.size() + others.size());
  const int num_batches = std::max(1, (num_train + options.batch_size - 1) / options.batch_size);
  const int anchors_per_batch = options.batch_size / 2;
  CyclicSampler anchor_sampler(anchors, &rng);
  CyclicSampler other_sampler(others, &rng);
  const int unlabelled_per_batch = unlabelled.empty() ? 0 : options.unlabelled_per_batch;
  std::optional<CyclicSampler> unlabelled_sampler;  // drawn only when used
  if (unlabelled_per_batch > 0) {
    std::vector<size_t> indices(unlabelled.size());
    std::iota(indices.begin(), indices.end(), size_t{0});
    unlabelled_sampler.emplace(indices, &rng);
  }
  std::uniform_real_distribution<float> brightness(-options.max_brightness, options.max_brightness);
  std::uniform_real_distribution<float> contrast(1.0 - options.max_contrast,
                                                 1.0 + options.max_contrast);
  const int max_shift_x = static_cast<int>(options.max_shift_fraction * impl_->input_width);
  const int max_shift_y = static_cast<int>(options.max_shift_fraction * impl_->input_height);
  std::uniform_int_distribution<int> shift_x(-max_shift_x, max_shift_x);
  std::uniform_int_distribution<int> shift_y(-max_shift_y, max_shift_y);
  std::uniform_real_distribution<float> zoom(1.0f, 1.0f + static_cast<float>(options.max_zoom));
  std::uniform_real_distribution<float> rotation(-static_cast<float>(options.max_rotation_deg),
                                                 static_cast<float>(options.max_rotation_deg));

  // Stochastic weight averaging (Izmailov et al., "Averaging Weights Leads to
  // Wider Optima and Better Generalization", UAI 2018): the last
  // num_averaged epochs run at a constant step and the weights after each of
  // their batches are averaged. Before them the step decays from
  // learning_rate along a cosine (to averaging_learning_rate, or to 0).
  const int num_averaged =
      options.average_fraction > 0.0
          ? std::clamp(static_cast<int>(std::lround(options.average_fraction * options.epochs)), 1,
                       options.epochs)
          : 0;
  const int first_averaged = options.epochs - num_averaged + 1;
  const double final_rate = num_averaged > 0 ? options.averaging_learning_rate : 0.0;
  const int num_decay_epochs = first_averaged - 1;
  std::vector<torch::Tensor> average;  // running mean of the parameters
  int64_t num_snapshots = 0;

  std::vector<torch::Tensor> best_state;
  double best_precision = -1.0;
  double best_loss = std::numeric_limits<double>::infinity();
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    const Timer epoch_timer;
    const bool averaging = epoch >= first_averaged;
    const double learning_rate =
        averaging ? final_rate
                  : final_rate + (options.learning_rate - final_rate) * 0.5 *
                                     (1.0 + std::cos(M_PI * (epoch - 1) / num_decay_epochs));
    for (auto& group : optimizer.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate);
    }
    network.train();
    double loss_sum = 0.0;
    for (int batch = 0; batch < num_batches; ++batch) {
      std::vector<GreyImage> batch_images;
      std::vector<float> labels;
      // Labelled frames first (anchors, then others), then the unlabelled ones.
      for (int k = 0; k < options.batch_size + unlabelled_per_batch; ++k) {
        const bool anchor = k < anchors_per_batch;
        const bool labelled = k < options.batch_size;
        const size_t index = anchor     ? anchor_sampler.Next()
                             : labelled ? other_sampler.Next()
                                        : unlabelled_sampler->Next();
        Augmentation augmentation;
        augmentation.brightness = brightness(rng);
        augmentation.contrast = contrast(rng);
        augmentation.shift_x = shift_x(rng);
        augmentation.shift_y = shift_y(rng);
        if (options.random_flips) {
          augmentation.flip_x = (rng() & 1) != 0;
          augmentation.flip_y = (rng() & 1) != 0;
        }
        // Drawn only when on, so the default draws stay as they were.
        if (options.max_zoom > 0.0) augmentation.zoom = zoom(rng);
        if (!anchor && options.zoom_others_anywhere && augmentation.zoom > 1.0f) {
          // The shift that moves the magnified window's centre by up to the
          // room it has, (zoom - 1) / 2 of a side, in destination pixels.
          const float room = 0.5f * (augmentation.zoom - 1.0f);
          std::uniform_real_distribution<float> offset(-room, room);
          augmentation.shift_x += static_cast<int>(std::lround(offset(rng) * impl_->input_width));
          augmentation.shift_y += static_cast<int>(std::lround(offset(rng) * impl_->input_height));
        }
        if (options.max_rotation_deg > 0.0) augmentation.rotation_deg = rotation(rng);
        batch_images.push_back(Augment(labelled ? images[index] : unlabelled[index], augmentation));
        if (labelled) labels.push_back(anchor ? 1.0f : -1.0f);
      }
      const torch::Tensor input = MakeInputBatch(*impl_, batch_images, {});
      const torch::Tensor target = torch::tensor(labels);
      const torch::Tensor scores = impl_->network->forward(input);
      torch::Tensor loss =
          torch::relu(options.margin - target * scores.slice(0, 0, options.batch_size)).mean();
      if (unlabelled_per_batch > 0) {
        // Non-negative PU risk: the unlabelled frames' loss as others, less
        // the prior share of anchors among them (estimated by the batch's
        // anchors scored as others), never below 0.
        const torch::Tensor unlabelled_as_others =
            torch::relu(options.margin + scores.slice(0, options.batch_size)).mean();
        const torch::Tensor anchors_as_others =
            torch::relu(options.margin + scores.slice(0, 0, anchors_per_batch)).mean();
        loss =
            loss + torch::relu(unlabelled_as_others - options.unlabelled_prior * anchors_as_others);
      }
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>();
      if (averaging) AccumulateAverage(network, &average, &num_snapshots);
      if (on_batch) on_batch(epoch, batch + 1, num_batches, loss_sum / (batch + 1));
    }

    RecalibrateBatchNorm(*impl_, images, anchors, others, options.batch_size);
    AnchorEpochReport epoch_report;
    epoch_report.epoch = epoch;
    epoch_report.train_loss = loss_sum / num_batches;
    const std::vector<float> validation_scores =
        ScoreImages(*impl_, validation_images, kValidationBatchSize);
    EvaluateValidation(validation_scores, validation_labels, options.margin, &epoch_report);
    epoch_report.seconds = epoch_timer.ElapsedSeconds();
    report.epochs.push_back(epoch_report);

    // Without validation anchors precision@k is NaN: rank by the loss alone.
    const double precision = std::isnan(epoch_report.validation_precision_at_k)
                                 ? 0.0
                                 : epoch_report.validation_precision_at_k;
    const double loss = epoch_report.validation_loss;
    const bool better = validation_images.empty() || precision > best_precision ||
                        (precision == best_precision && loss < best_loss);
    if (better && num_averaged == 0) {
      best_precision = precision;
      best_loss = loss;
      report.best_epoch = epoch;
      if (epoch < options.epochs)
        best_state = CloneState(network);
      else
        best_state.clear();  // the current weights are the best
    }
    if (on_epoch) on_epoch(epoch_report);
  }
  if (num_averaged > 0) {
    const Timer average_timer;
    torch::NoGradGuard no_grad;
    size_t index = 0;
    for (torch::Tensor& parameter : network.parameters()) parameter.copy_(average[index++]);
    RecalibrateBatchNorm(*impl_, images, anchors, others, options.batch_size);
    report.num_averaged_epochs = num_averaged;
    report.averaged.epoch = 0;
    report.averaged.train_loss = std::numeric_limits<double>::quiet_NaN();
    EvaluateValidation(ScoreImages(*impl_, validation_images, kValidationBatchSize),
                       validation_labels, options.margin, &report.averaged);
    report.averaged.seconds = average_timer.ElapsedSeconds();
  } else if (!best_state.empty()) {
    RestoreState(best_state, network);
  }
  network.eval();
  report.seconds = timer.ElapsedSeconds();
  return report;
}

}  // namespace anchorloc
