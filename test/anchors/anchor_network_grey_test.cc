// AnchorNetworkImpl::ForwardGrey (the scoring path: conv1 on the weights
// summed over its input channels) against forward() on the grey frame
// replicated to three channels. Links libtorch (test/anchors/CMakeLists.txt).
#include "anchors/anchor_network.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace anchorloc {
namespace {

TEST(AnchorNetwork, GreyForwardEqualsReplicatedForward) {
  torch::manual_seed(3);
  AnchorNetwork network;
  // Non-trivial batch-norm statistics and shifts, so that eval mode is not the identity.
  {
    torch::NoGradGuard no_grad;
    for (auto& buffer : network->named_buffers()) {
      if (buffer.key().find("running_mean") != std::string::npos) buffer.value().normal_(0.0, 0.1);
      if (buffer.key().find("running_var") != std::string::npos) buffer.value().uniform_(0.5, 2.0);
    }
    for (auto& parameter : network->named_parameters()) {
      if (parameter.key().find("bn") != std::string::npos &&
          parameter.key().find("bias") != std::string::npos) {
        parameter.value().normal_(0.0, 0.1);
      }
    }
  }
  network->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor grey = torch::randn({5, 1, 48, 64});
  const torch::Tensor replicated =
      grey.expand({5, 3, 48, 64}).contiguous(at::MemoryFormat::ChannelsLast);
  const torch::Tensor expected = network->forward(replicated);
  const torch::Tensor actual = network->ForwardGrey(grey);
  ASSERT_EQ(actual.sizes(), expected.sizes());
  // Only the summation order in conv1 differs: float rounding, relative 1e-4
  // of the score spread.
  const double spread = expected.abs().max().item<double>();
  ASSERT_GT(spread, 0.0);
  EXPECT_LT((actual - expected).abs().max().item<double>(), 1e-4 * spread + 1e-6);
  // The scores differ from frame to frame (the comparison is not vacuous).
  EXPECT_GT((expected - expected[0]).abs().max().item<double>(), 1e-3 * spread);
}

}  // namespace
}  // namespace anchorloc
