// The network has the paper's shape: ResNet18 (He et al. 2016, Table 1) cut
// after conv3_x, one output score. Every count below is worked out by hand.
#include <map>

#include <gtest/gtest.h>

#include "anchors/anchor_detector.h"

namespace anchorloc {
namespace {

// k x k convolution without bias.
constexpr int64_t Conv(int64_t k, int64_t in, int64_t out) { return k * k * in * out; }
// Batch norm: scale and shift per channel (running statistics are buffers).
constexpr int64_t BatchNorm(int64_t channels) { return 2 * channels; }

TEST(AnchorNetwork, ParameterCountsAreTruncatedResNet18ByHand) {
  const AnchorDetector detector(128, 96, 1);
  std::map<std::string, int64_t> counts;
  for (const auto& [name, count] : detector.ParameterCounts()) counts[name] = count;

  // conv1: 7x7, 3 -> 64, stride 2, then bn1.
  std::map<std::string, int64_t> expected = {{"conv1.weight", Conv(7, 3, 64)},  // 9408
                                             {"bn1.weight", 64},
                                             {"bn1.bias", 64}};
  // conv2_x (layer1): two basic blocks of two 3x3 64 -> 64 convolutions.
  for (const std::string block : {"layer1.0.", "layer1.1."}) {
    expected[block + "conv1.weight"] = Conv(3, 64, 64);  // 36864
    expected[block + "bn1.weight"] = expected[block + "bn1.bias"] = 64;
    expected[block + "conv2.weight"] = Conv(3, 64, 64);
    expected[block + "bn2.weight"] = expected[block + "bn2.bias"] = 64;
  }
  // conv3_x (layer2): the first block halves the resolution (3x3 64 -> 128
  // at stride 2, 1x1 projection shortcut), the second is 128 -> 128.
  expected["layer2.0.conv1.weight"] = Conv(3, 64, 128);         // 73728
  expected["layer2.0.conv2.weight"] = Conv(3, 128, 128);        // 147456
  expected["layer2.0.downsample.0.weight"] = Conv(1, 64, 128);  // 8192
  expected["layer2.0.downsample.1.weight"] = expected["layer2.0.downsample.1.bias"] = 128;
  expected["layer2.1.conv1.weight"] = expected["layer2.1.conv2.weight"] = Conv(3, 128, 128);
  for (const std::string block : {"layer2.0.", "layer2.1."}) {
    expected[block + "bn1.weight"] = expected[block + "bn1.bias"] = 128;
    expected[block + "bn2.weight"] = expected[block + "bn2.bias"] = 128;
  }
  // conv4_x and conv5_x are gone; fc maps the 128 pooled channels to one score.
  expected["fc.weight"] = 128;
  expected["fc.bias"] = 1;
  EXPECT_EQ(counts, expected);

  // Totals: 9408 + 128 (stem) + 2 x (2 x 36864 + 256) (layer1 = 147968)
  // + (73728 + 147456 + 8192 + 768) + (2 x 147456 + 512) (layer2 = 525568)
  // + 129 (fc) = 683201, against 11689512 for the full ResNet18.
  EXPECT_EQ(detector.NumParameters(), 683201);
  int64_t sum = 0;
  for (const auto& [name, count] : expected) sum += count;
  EXPECT_EQ(sum, 683201);
}

TEST(AnchorNetwork, OneScorePerImageAtAnyInputSize) {
  for (const auto& [width, height] :
       std::vector<std::pair<int, int>>{{128, 96}, {64, 48}, {50, 37}}) {
    const AnchorDetector detector(width, height, 1);
    std::vector<GreyImage> images(3, GreyImage(width, height));
    for (size_t i = 0; i < images.size(); ++i) {
      for (size_t p = 0; p < images[i].pixels.size(); ++p) {
        images[i].pixels[p] = static_cast<float>((p * (i + 3)) % 17) / 16.0f;
      }
    }
    const std::vector<float> scores = detector.Score(images, 1);
    ASSERT_EQ(scores.size(), 3u) << width << "x" << height;
    // Different images, different scores (the network is not constant).
    EXPECT_NE(scores[0], scores[1]);
    EXPECT_NE(scores[1], scores[2]);
  }
}

TEST(AnchorNetwork, SameSeedSameWeights) {
  std::vector<GreyImage> images(2, GreyImage(64, 48));
  for (size_t p = 0; p < images[0].pixels.size(); ++p) images[0].pixels[p] = (p % 7) / 6.0f;
  const std::vector<float> a = AnchorDetector(64, 48, 7).Score(images, 1);
  const std::vector<float> b = AnchorDetector(64, 48, 7).Score(images, 1);
  const std::vector<float> c = AnchorDetector(64, 48, 8).Score(images, 1);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace anchorloc
