// Internal to lib/anchors (includes libtorch): the state behind
// AnchorDetector, shared by anchor_detector.cc and anchor_training.cc.
#pragma once

#include <vector>

#include <torch/types.h>

#include "anchors/anchor_detector.h"
#include "anchors/anchor_network.h"

namespace anchorloc {

struct AnchorDetector::Impl {
  AnchorNetwork network;
  int input_width = 0;
  int input_height = 0;
  float mean = 0.5f;
  float stddev = 0.25f;
};

// Sets libtorch's intra-op thread count (0 = every core).
void SetTorchThreads(int num_threads);

// Normalised network input N x 3 x H x W from images at the input size
// (indices select the images; empty = all).
torch::Tensor MakeInputBatch(const AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                             const std::vector<size_t>& indices);

// Throws "<what>: image i is WxH, the network input is WxH" for the first
// image not at the network's input size.
void RequireInputSize(const AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                      const char* what);

// Resets every batch-norm layer's running statistics and re-estimates them
// as the cumulative average over forward passes of `batches` (indices into
// images) in training mode, without gradients; leaves the network in eval mode.
void ReestimateBatchNorm(AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                         const std::vector<std::vector<size_t>>& batches);

// Scores in eval mode without gradients (inference mode, grey input), in
// batches of `batch_size`.
std::vector<float> ScoreImages(AnchorDetector::Impl& impl, const std::vector<GreyImage>& images,
                               int batch_size);

}  // namespace anchorloc
