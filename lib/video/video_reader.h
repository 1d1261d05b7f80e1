// Frames of a video file decoded in process (FFmpeg's libavformat and
// libavcodec; any container and codec the Debian build reads, H.264 in mp4
// among them), as 8-bit grey bitmaps in presentation order with their times.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "image/bitmap.h"

namespace anchorloc {

struct VideoReaderOptions {
  // Every frame_step-th decoded frame is returned (1: all).
  int frame_step = 1;
  // Frames before start_time_s or after end_time_s (s from the stream's
  // start; end_time_s < 0: to the end) are skipped.
  double start_time_s = 0.0;
  double end_time_s = -1.0;
  bool Check() const;
};

// A decoded frame: its number among all decoded frames (from 0, before the
// step), its presentation time (s from the stream's first frame) and its
// pixels in grey (full range 0 to 255).
struct VideoFrame {
  int64_t index = 0;
  double time_s = 0.0;
  Bitmap grey;
};

// Reads a video's frames in order. Throws anchorloc::Error naming the file
// if it cannot be opened, holds no video stream, or its codec is unknown;
// Next() throws naming the file and frame if decoding fails.
class VideoReader {
 public:
  VideoReader(const std::filesystem::path& path, const VideoReaderOptions& options);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  int width() const;
  int height() const;
  // Frames per second the stream declares (0 if it declares none).
  double frame_rate() const;
  // The codec's name ("h264").
  std::string codec_name() const;

  // The next frame the options select; nullopt at the end of the stream.
  std::optional<VideoFrame> Next();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace anchorloc
