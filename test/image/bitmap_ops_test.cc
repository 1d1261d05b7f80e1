#include "image/bitmap_ops.h"

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

TEST(ToGreyBitmap, WeighsRgbByRec709AndKeepsGrey) {
  Bitmap rgb(2, 1, 3);
  rgb.data = {255, 0, 0, 10, 200, 30};
  const Bitmap grey = ToGreyBitmap(rgb);
  ASSERT_EQ(grey.channels, 1);
  EXPECT_EQ(grey.At(0, 0), 54);   // 0.2126 * 255 = 54.2
  EXPECT_EQ(grey.At(1, 0), 147);  // 2.126 + 143.04 + 2.166 = 147.3
  EXPECT_EQ(ToGreyBitmap(grey).data, grey.data);
  EXPECT_THROW(ToGreyBitmap(Bitmap(1, 1, 2)), Error);
}

TEST(ResizeBilinear, KeepsAConstantAndAveragesWhenHalving) {
  Bitmap constant(7, 5, 1);
  constant.data.assign(constant.data.size(), 77);
  for (const auto& [width, height] : {std::pair{3, 2}, std::pair{14, 11}, std::pair{1, 1}}) {
    const Bitmap resized = ResizeBilinear(constant, width, height);
    ASSERT_EQ(resized.width, width);
    ASSERT_EQ(resized.height, height);
    for (const uint8_t value : resized.data) EXPECT_EQ(value, 77);
  }
  // Columns 0, 100, 0, 100 halved: each output pixel a blend of both.
  Bitmap stripes(4, 1, 1);
  stripes.data = {0, 100, 0, 100};
  const Bitmap halved = ResizeBilinear(stripes, 2, 1);
  for (const uint8_t value : halved.data) {
    EXPECT_GT(value, 20);
    EXPECT_LT(value, 80);
  }
  EXPECT_THROW(ResizeBilinear(stripes, 0, 1), Error);
}

}  // namespace
}  // namespace anchorloc
