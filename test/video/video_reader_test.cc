// VideoReader on videos the real ffmpeg encodes (H.264 in mp4) from frames
// this test draws, and on bad files.
#include "video/video_reader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "image/png_io.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

// 12 frames of 320 x 240 at 10 frames/s: a grey ramp with a bright square
// moving 8 px a frame (frame_000.png ...), and their H.264 mp4 (near
// lossless: CRF 4) as video.mp4.
class VideoReaderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir("video_reader");
    for (int k = 0; k < kNumFrames; ++k) {
      Bitmap frame(320, 240, 1);
      for (int r = 0; r < frame.height; ++r) {
        for (int c = 0; c < frame.width; ++c) {
          const bool square = c >= 40 + 8 * k && c < 100 + 8 * k && r >= 80 && r < 140;
          frame.At(c, r) = static_cast<uint8_t>(square ? 230 : 20 + (c + r) / 3);
        }
      }
      WritePng(frame, dir_->path() / StrCat("frame_", k < 10 ? "00" : "0", k, ".png"));
      frames_.push_back(frame);
    }
    const test::CommandResult encoded = test::RunCommand(
        StrCat("ffmpeg -nostdin -v error -framerate 10 -i ",
               test::ShellQuote((dir_->path() / "frame_%03d.png").string()),
               " -c:v libx264 -crf 4 -pix_fmt yuv420p ", test::ShellQuote(Video().string())));
    ASSERT_EQ(encoded.exit_code, 0) << encoded.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    frames_.clear();
  }
  static fs::path Video() { return dir_->path() / "video.mp4"; }

  static constexpr int kNumFrames = 12;
  static inline test::TempDir* dir_ = nullptr;
  static inline std::vector<Bitmap> frames_;
};

double MeanAbsoluteDifference(const Bitmap& a, const Bitmap& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.data.size(); ++i) sum += std::abs(a.data[i] - b.data[i]);
  return sum / static_cast<double>(a.data.size());
}

// Every frame in order, at 0.1 s steps, its grey levels within 1.5 on
// average of the drawing's (the luma's 16 to 235 range stretched back).
TEST_F(VideoReaderTest, DecodesEveryFrameWithItsTimeAndGreyLevels) {
  VideoReader reader(Video(), {});
  EXPECT_EQ(reader.width(), 320);
  EXPECT_EQ(reader.height(), 240);
  EXPECT_NEAR(reader.frame_rate(), 10.0, 1e-6);
  EXPECT_EQ(reader.codec_name(), "h264");
  int num_frames = 0;
  while (const std::optional<VideoFrame> frame = reader.Next()) {
    ASSERT_LT(num_frames, kNumFrames);
    EXPECT_EQ(frame->index, num_frames);
    EXPECT_NEAR(frame->time_s, 0.1 * num_frames, 1e-6);
    ASSERT_EQ(frame->grey.width, 320);
    ASSERT_EQ(frame->grey.channels, 1);
    EXPECT_LT(MeanAbsoluteDifference(frame->grey, frames_[num_frames]), 1.5) << num_frames;
    ++num_frames;
  }
  EXPECT_EQ(num_frames, kNumFrames);
}

// Step 3 from 0.25 s to 0.95 s: frames 3, 6 and 9 (times 0.3, 0.6, 0.9).
TEST_F(VideoReaderTest, SelectsFramesByStepAndTimeRange) {
  VideoReaderOptions options;
  options.frame_step = 3;
  options.start_time_s = 0.25;
  options.end_time_s = 0.95;
  VideoReader reader(Video(), options);
  std::vector<int64_t> indices;
  while (const std::optional<VideoFrame> frame = reader.Next()) indices.push_back(frame->index);
  EXPECT_EQ(indices, (std::vector<int64_t>{3, 6, 9}));
}

TEST_F(VideoReaderTest, BadFilesAreErrorsNamingThem) {
  const auto expect_error = [](const fs::path& path, const std::string& what) {
    try {
      VideoReader reader(path, {});
      while (reader.Next()) {
      }
      ADD_FAILURE() << path << ": no error";
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find(what), std::string::npos) << error.what();
    }
  };
  expect_error(dir_->path() / "missing.mp4", "no such video file");
  const fs::path text = dir_->path() / "text.mp4";
  std::ofstream(text) << "not a video\n";
  expect_error(text, "cannot open the video");
  // The first half of the file: the index (at its end) is missing.
  const std::string bytes = ReadFileContents(Video());
  const fs::path truncated = dir_->path() / "truncated.mp4";
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expect_error(truncated, "");
  // A still image is a video stream of one frame; sound alone is none.
  const fs::path audio = dir_->path() / "audio.m4a";
  ASSERT_EQ(test::RunCommand(StrCat("ffmpeg -nostdin -v error -f lavfi -i sine=duration=0.5 ",
                                    test::ShellQuote(audio.string())))
                .exit_code,
            0);
  expect_error(audio, "no video stream");
  VideoReaderOptions bad;
  bad.frame_step = 0;
  EXPECT_THROW(VideoReader(Video(), bad), Error);
}

}  // namespace
}  // namespace anchorloc
