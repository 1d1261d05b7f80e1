// The frames to localize, one after another: decoded from a video file or
// read from an image folder in name order, in 8-bit grey with their names.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "video/video_reader.h"

namespace anchorloc {

// A frame: its name (a video's "frame_%06d" by decoded frame number, a
// folder's file name), its number in the source, its time (s; a folder's
// frames have none: -1) and its pixels.
struct SourceFrame {
  std::string name;
  int64_t index = 0;
  double time_s = -1.0;
  Bitmap grey;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame; nullopt after the last. Throws anchorloc::Error naming
  // the file that cannot be read.
  virtual std::optional<SourceFrame> Next() = 0;
};

// The frames of a video file (options as VideoReader's). Throws like
// VideoReader.
std::unique_ptr<FrameSource> OpenVideoFrames(const std::filesystem::path& path,
                                             const VideoReaderOptions& options);

// The image files (png, jpg, jpeg, tif, tiff, bmp; any case) directly in
// `folder`, by name, every frame_step-th from the first. Throws naming the
// folder if it does not exist or holds no image.
std::unique_ptr<FrameSource> OpenFolderFrames(const std::filesystem::path& folder, int frame_step);

// A folder that grows while it is read (a camera writing frames): Next waits
// for the next image file, in name order after the last one returned, and
// returns nullopt once none has appeared for idle_timeout_s. Files whose
// names start with '.' are ignored: write each frame under such a name and
// rename it into place. A file that cannot be read yet (still being written)
// is read again every poll_interval_s until idle_timeout_s has passed; a
// file named before the last one returned is skipped with a warning. Throws
// naming the folder if it does not exist.
struct FolderWatchOptions {
  int frame_step = 1;             // every this many new files
  double idle_timeout_s = 5.0;    // s without a new file: the end
  double poll_interval_s = 0.02;  // s between looks at the folder
  bool Check() const;
};
std::unique_ptr<FrameSource> WatchFolderFrames(const std::filesystem::path& folder,
                                               const FolderWatchOptions& options);

// A video frame's name: "frame_" and its number in 6 digits.
std::string VideoFrameName(int64_t index);

}  // namespace anchorloc
