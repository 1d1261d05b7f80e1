#include "anchors/anchor_network.h"

#include <torch/nn/functional/activation.h>
#include <torch/nn/functional/conv.h>
#include <torch/nn/functional/pooling.h>
#include <torch/nn/init.h>

namespace anchorloc {
namespace {

torch::nn::Conv2d Conv(int64_t in_channels, int64_t out_channels, int64_t kernel, int64_t stride) {
  return torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, out_channels, kernel)
                               .stride(stride)
                               .padding(kernel / 2)
                               .bias(false));
}

// torchvision's initialisation: He normal (fan out) for convolutions, unit
// scale and zero shift for batch norm.
void InitializeWeights(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& child : module.modules(/*include_self=*/false)) {
    if (auto* conv = child->as<torch::nn::Conv2d>()) {
      torch::nn::init::kaiming_normal_(conv->weight, /*a=*/0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* bn = child->as<torch::nn::BatchNorm2d>()) {
      torch::nn::init::ones_(bn->weight);
      torch::nn::init::zeros_(bn->bias);
    }
  }
}

}  // namespace

BasicBlockImpl::BasicBlockImpl(int64_t in_channels, int64_t out_channels, int64_t stride) {
  conv1_ = register_module("conv1", Conv(in_channels, out_channels, 3, stride));
  bn1_ = register_module("bn1", torch::nn::BatchNorm2d(out_channels));
  conv2_ = register_module("conv2", Conv(out_channels, out_channels, 3, 1));
  bn2_ = register_module("bn2", torch::nn::BatchNorm2d(out_channels));
  if (stride != 1 || in_channels != out_channels) {
    downsample_ = register_module("downsample",
                                  torch::nn::Sequential(Conv(in_channels, out_channels, 1, stride),
                                                        torch::nn::BatchNorm2d(out_channels)));
  }
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& input) {
  torch::Tensor x = torch::relu(bn1_->forward(conv1_->forward(input)));
  x = bn2_->forward(conv2_->forward(x));
  const torch::Tensor shortcut = downsample_ ? downsample_->forward(input) : input;
  return torch::relu(x + shortcut);
}

AnchorNetworkImpl::AnchorNetworkImpl() {
  conv1_ = register_module("conv1", Conv(3, 64, 7, 2));
  bn1_ = register_module("bn1", torch::nn::BatchNorm2d(64));
  max_pool_ = register_module(
      "max_pool", torch::nn::MaxPool2d(torch::nn::MaxPool2dOptions(3).stride(2).padding(1)));
  layer1_ = register_module("layer1",
                            torch::nn::Sequential(BasicBlock(64, 64, 1), BasicBlock(64, 64, 1)));
  layer2_ = register_module("layer2",
                            torch::nn::Sequential(BasicBlock(64, 128, 2), BasicBlock(128, 128, 1)));
  fc_ = register_module("fc", torch::nn::Linear(128, 1));
  InitializeWeights(*this);
}

torch::Tensor AnchorNetworkImpl::forward(const torch::Tensor& input) {
  return ForwardAfterConv1(conv1_->forward(input));
}

torch::Tensor AnchorNetworkImpl::ForwardAfterConv1(const torch::Tensor& conv1_output) {
  torch::Tensor x = max_pool_->forward(torch::relu(bn1_->forward(conv1_output)));
  x = layer2_->forward(layer1_->forward(x));
  x = x.mean({2, 3});  // global average pooling
  return fc_->forward(x).squeeze(1);
}

}  // namespace anchorloc
