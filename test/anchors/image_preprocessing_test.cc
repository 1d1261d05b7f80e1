#include "anchors/image_preprocessing.h"

#include <fstream>

#include <gtest/gtest.h>

#include "image/png_io.h"
#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {

GreyImage Ramp(int width, int height) {
  GreyImage image(width, height);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c)
      image.At(c, r) = static_cast<float>((3 * c + 5 * r) % 11) / 10.0f;
  }
  return image;
}

TEST(ToGrey, GreyAndRgbWeights) {
  Bitmap grey(2, 1, 1);
  grey.data = {0, 255};
  EXPECT_EQ(ToGrey(grey).pixels, (std::vector<float>{0.0f, 1.0f}));
  Bitmap rgb(1, 1, 3);
  rgb.data = {255, 0, 0};
  EXPECT_NEAR(ToGrey(rgb).pixels[0], 0.299f, 1e-6f);
}

TEST(ResizeArea, IntegerFactorIsTheBlockMean) {
  const GreyImage image = Ramp(8, 6);
  const GreyImage half = ResizeArea(image, 4, 3);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      const float mean = 0.25f * (image.At(2 * c, 2 * r) + image.At(2 * c + 1, 2 * r) +
                                  image.At(2 * c, 2 * r + 1) + image.At(2 * c + 1, 2 * r + 1));
      EXPECT_NEAR(half.At(c, r), mean, 1e-6f) << c << "," << r;
    }
  }
}

TEST(ResizeArea, FractionalFactorWeighsByCoverage) {
  // 3 -> 2 columns: output 0 covers [0, 1.5) = p0 + 0.5 p1, output 1 covers [1.5, 3).
  GreyImage row(3, 1);
  row.pixels = {0.0f, 0.6f, 0.9f};
  const GreyImage out = ResizeArea(row, 2, 1);
  EXPECT_NEAR(out.pixels[0], (0.0f + 0.5f * 0.6f) / 1.5f, 1e-6f);
  EXPECT_NEAR(out.pixels[1], (0.5f * 0.6f + 0.9f) / 1.5f, 1e-6f);
  // The mean grey level is kept when the factor divides evenly (8 -> 5 does
  // not, 10 -> 4 does: each output covers 2.5 inputs).
  const GreyImage ramp = Ramp(10, 4);
  const GreyImage small = ResizeArea(ramp, 4, 2);
  double in = 0.0, outsum = 0.0;
  for (float v : ramp.pixels) in += v;
  for (float v : small.pixels) outsum += v;
  EXPECT_NEAR(in / ramp.pixels.size(), outsum / small.pixels.size(), 1e-6);
  // Same size: a copy; constants stay constant when upsampling too.
  EXPECT_EQ(ResizeArea(ramp, 10, 4).pixels, ramp.pixels);
  GreyImage flat(3, 2);
  flat.pixels.assign(6, 0.25f);
  for (float v : ResizeArea(flat, 7, 5).pixels) EXPECT_NEAR(v, 0.25f, 1e-6f);
  EXPECT_THROW(ResizeArea(flat, 0, 5), Error);
}

TEST(NetworkInputSize, LongerSideBecomesImageSize) {
  int w = 0, h = 0;
  NetworkInputSize(640, 480, 128, &w, &h);
  EXPECT_EQ(w, 128);
  EXPECT_EQ(h, 96);
  NetworkInputSize(480, 640, 160, &w, &h);
  EXPECT_EQ(w, 120);
  EXPECT_EQ(h, 160);
  EXPECT_THROW(NetworkInputSize(0, 480, 128, &w, &h), Error);
}

TEST(Augment, ShiftReplicatesEdgesThenContrastAndBrightness) {
  const GreyImage image = Ramp(5, 4);
  Augmentation shift;
  shift.shift_x = 2;
  shift.shift_y = -1;
  const GreyImage shifted = Augment(image, shift);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 5; ++c) {
      EXPECT_NEAR(shifted.At(c, r), image.At(std::max(c - 2, 0), std::min(r + 1, 3)), 1e-6f);
    }
  }
  Augmentation mirror = shift;
  mirror.flip_x = mirror.flip_y = true;
  const GreyImage mirrored = Augment(image, mirror);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 5; ++c) {
      EXPECT_NEAR(mirrored.At(c, r), image.At(4 - std::max(c - 2, 0), 3 - std::min(r + 1, 3)),
                  1e-6f);
    }
  }
  GreyImage flat(2, 1);
  flat.pixels = {0.4f, 0.6f};
  Augmentation photometric;
  photometric.contrast = 2.0f;
  photometric.brightness = 0.1f;
  const GreyImage out = Augment(flat, photometric);
  EXPECT_NEAR(out.pixels[0], 0.5f + 2.0f * -0.1f + 0.1f, 1e-6f);
  EXPECT_NEAR(out.pixels[1], 0.5f + 2.0f * 0.1f + 0.1f, 1e-6f);
  photometric.brightness = 5.0f;
  for (float v : Augment(flat, photometric).pixels) EXPECT_EQ(v, 1.0f);
}

TEST(Augment, ZoomAndRotationAboutTheCentre) {
  // A 9 x 9 ramp, centre (4, 4): zoom 2 maps (4 + d) to (4 + d / 2).
  const GreyImage image = Ramp(9, 9);
  Augmentation zoom;
  zoom.zoom = 2.0f;
  const GreyImage zoomed = Augment(image, zoom);
  EXPECT_NEAR(zoomed.At(4, 4), image.At(4, 4), 1e-6f);
  EXPECT_NEAR(zoomed.At(8, 4), image.At(6, 4), 1e-6f);
  EXPECT_NEAR(zoomed.At(5, 4), 0.5f * (image.At(4, 4) + image.At(5, 4)), 1e-6f);  // bilinear
  // 90 degrees clockwise on screen (y down): the pixel right of the centre
  // moves below it.
  Augmentation turn;
  turn.rotation_deg = 90.0f;
  const GreyImage turned = Augment(image, turn);
  EXPECT_NEAR(turned.At(4, 6), image.At(6, 4), 1e-5f);
  EXPECT_NEAR(turned.At(2, 4), image.At(4, 6), 1e-5f);
  // Zoom 1 and no rotation take the integer path: as the shift alone.
  Augmentation none;
  none.shift_x = 1;
  Augmentation unit = none;
  unit.zoom = 1.0f;
  EXPECT_EQ(Augment(image, unit).pixels, Augment(image, none).pixels);
  // Mirroring comes first: a mirrored zoom is the zoom of the mirror.
  Augmentation mirrored_zoom = zoom;
  mirrored_zoom.flip_x = true;
  Augmentation mirror;
  mirror.flip_x = true;
  const GreyImage a = Augment(image, mirrored_zoom);
  const GreyImage b = Augment(Augment(image, mirror), zoom);
  for (size_t i = 0; i < a.pixels.size(); ++i) EXPECT_NEAR(a.pixels[i], b.pixels[i], 1e-5f);
}

TEST(LoadNetworkInputs, ReadsInParallelAndNamesAMissingFile) {
  test::TempDir dir("load");
  std::vector<std::string> names;
  for (int i = 0; i < 7; ++i) {
    Bitmap bitmap(40, 30, 1);
    for (size_t p = 0; p < bitmap.data.size(); ++p)
      bitmap.data[p] = static_cast<uint8_t>(p * (i + 1));
    names.push_back("f" + std::to_string(i) + ".png");
    WritePng(bitmap, dir / names.back());
  }
  size_t last_reported = 0;
  const std::vector<GreyImage> images =
      LoadNetworkInputs(dir.path(), names, 20, 15, 3, [&](size_t n) { last_reported = n; });
  ASSERT_EQ(images.size(), 7u);
  EXPECT_EQ(last_reported, 7u);
  for (size_t i = 0; i < names.size(); ++i) {
    const GreyImage expected = ResizeArea(ToGrey(ReadPng(dir / names[i])), 20, 15);
    EXPECT_EQ(images[i].pixels, expected.pixels) << names[i];
  }
  names.insert(names.begin() + 3, "missing.png");
  try {
    LoadNetworkInputs(dir.path(), names, 20, 15, 2);
    FAIL() << "no error for a missing file";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("missing.png"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace anchorloc
