// The anchor classifier network (libtorch; include only from lib/anchors .cc
// files): ResNet18 (He et al., "Deep Residual Learning for Image
// Recognition", CVPR 2016) cut after conv3_x, as in Taira et al. Sec. 4:
// conv1 + max pool, conv2_x (layer1), conv3_x (layer2), global average
// pooling and a fully connected layer giving one anchor score.
#pragma once

#include <cstdint>

#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/pooling.h>

namespace anchorloc {

// ResNet's basic block: two 3x3 convolutions with batch norm and an identity
// (or 1x1 strided projection) shortcut.
class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int64_t in_channels, int64_t out_channels, int64_t stride);
  torch::Tensor forward(const torch::Tensor& input);

 private:
  torch::nn::Conv2d conv1_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr};
  torch::nn::Conv2d conv2_{nullptr};
  torch::nn::BatchNorm2d bn2_{nullptr};
  torch::nn::Sequential downsample_{nullptr};  // empty holder: identity shortcut
};
TORCH_MODULE(BasicBlock);

// Input N x 3 x H x W (normalised grey replicated to three channels; H and W
// multiples of 8), output N scores (higher = more likely an anchor).
// Parameter names follow torchvision's resnet18 (conv1, bn1, layer1.0.conv1,
// ..., layer2.0.downsample.0, fc).
class AnchorNetworkImpl : public torch::nn::Module {
 public:
  AnchorNetworkImpl();
  torch::Tensor forward(const torch::Tensor& input);

 private:
  // Everything after conv1: batch norm, pooling, layer1, layer2, head.
  torch::Tensor ForwardAfterConv1(const torch::Tensor& conv1_output);

  torch::nn::Conv2d conv1_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr};
  torch::nn::MaxPool2d max_pool_{nullptr};
  torch::nn::Sequential layer1_{nullptr};
  torch::nn::Sequential layer2_{nullptr};
  torch::nn::Linear fc_{nullptr};
};
TORCH_MODULE(AnchorNetwork);

}  // namespace anchorloc
