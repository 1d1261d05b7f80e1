#include "image/png_io.h"

#include <fstream>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace {

Bitmap Gradient(int width, int height, int channels) {
  Bitmap bitmap(width, height, channels);
  for (int row = 0; row < height; ++row) {
    for (int column = 0; column < width; ++column) {
      for (int channel = 0; channel < channels; ++channel) {
        bitmap.At(column, row, channel) =
            static_cast<uint8_t>((7 * column + 13 * row + 101 * channel) % 256);
      }
    }
  }
  return bitmap;
}

TEST(PngIo, GreyAndRgbRoundTrip) {
  const test::TempDir dir("png_round_trip");
  for (const int channels : {1, 3}) {
    const Bitmap bitmap = Gradient(37, 23, channels);
    const auto path = dir / ("image_" + std::to_string(channels) + ".png");
    WritePng(bitmap, path);
    const Bitmap read = ReadPng(path);
    EXPECT_EQ(read.width, 37);
    EXPECT_EQ(read.height, 23);
    EXPECT_EQ(read.channels, channels);
    EXPECT_EQ(read.data, bitmap.data);
  }
}

TEST(PngIo, EqualBitmapsGiveByteIdenticalFiles) {
  const test::TempDir dir("png_deterministic");
  WritePng(Gradient(64, 48, 1), dir / "a.png");
  WritePng(Gradient(64, 48, 1), dir / "b.png");
  EXPECT_TRUE(test::FilesIdentical(dir / "a.png", dir / "b.png"));
  Bitmap changed = Gradient(64, 48, 1);
  changed.At(10, 10) ^= 1;
  WritePng(changed, dir / "c.png");
  EXPECT_FALSE(test::FilesIdentical(dir / "a.png", dir / "c.png"));
}

TEST(PngIo, ErrorsNameTheFile) {
  const test::TempDir dir("png_errors");
  { std::ofstream(dir / "not_png.png") << "hello, this is not a PNG file"; }
  try {
    ReadPng(dir / "not_png.png");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("not_png.png"), std::string::npos);
  }
  // A truncated PNG fails inside libpng; the error must still surface as anchorloc::Error.
  WritePng(Gradient(64, 48, 1), dir / "full.png");
  const std::string bytes = ReadFileContents(dir / "full.png");
  {
    std::ofstream truncated(dir / "truncated.png", std::ios::binary);
    truncated.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  EXPECT_THROW(ReadPng(dir / "truncated.png"), Error);
  EXPECT_THROW(ReadPng(dir / "missing.png"), Error);
  EXPECT_THROW(WritePng(Bitmap(4, 4, 2), dir / "two_channels.png"), Error);
  Bitmap malformed(4, 4, 1);
  malformed.data.pop_back();
  EXPECT_THROW(WritePng(malformed, dir / "short.png"), Error);
  EXPECT_THROW(WritePng(Gradient(4, 4, 1), dir / "no_such_folder" / "x.png"), Error);
}

}  // namespace
}  // namespace anchorloc
