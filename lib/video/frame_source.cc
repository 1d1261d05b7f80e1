#include "video/frame_source.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>
#include <thread>

#include <glog/logging.h>

#include "image/bitmap_ops.h"
#include "util/error.h"
#include "util/option_check.h"
#include "util/string.h"
#include "util/timer.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

class VideoFrames : public FrameSource {
 public:
  VideoFrames(const fs::path& path, const VideoReaderOptions& options) : reader_(path, options) {}
  std::optional<SourceFrame> Next() override {
    std::optional<VideoFrame> frame = reader_.Next();
    if (!frame) return std::nullopt;
    return SourceFrame{VideoFrameName(frame->index), frame->index, frame->time_s,
                       std::move(frame->grey)};
  }

 private:
  VideoReader reader_;
};

class FolderFrames : public FrameSource {
 public:
  // The files' names and their positions among the folder's images.
  FolderFrames(fs::path folder, std::vector<std::pair<std::string, int64_t>> files)
      : folder_(std::move(folder)), files_(std::move(files)) {}
  std::optional<SourceFrame> Next() override {
    if (next_ >= files_.size()) return std::nullopt;
    const auto& [name, index] = files_[next_++];
    return SourceFrame{name, index, -1.0, ReadGreyImage(folder_ / name)};
  }

 private:
  fs::path folder_;
  std::vector<std::pair<std::string, int64_t>> files_;
  size_t next_ = 0;
};

bool IsImageFile(const fs::path& path) {
  const std::string extension = StringToLower(path.extension().string());
  return extension == ".png" || extension == ".jpg" || extension == ".jpeg" ||
         extension == ".tif" || extension == ".tiff" || extension == ".bmp";
}

class WatchedFolderFrames : public FrameSource {
 public:
  WatchedFolderFrames(fs::path folder, const FolderWatchOptions& options)
      : folder_(std::move(folder)), options_(options) {}

  std::optional<SourceFrame> Next() override {
    Timer idle;
    while (true) {
      std::optional<std::string> name = NextName();
      if (name) {
        // Taken or skipped by the frame step, counted either way.
        const int64_t index = num_seen_++;
        last_name_ = *name;
        if (index % options_.frame_step != 0) continue;
        return SourceFrame{*name, index, -1.0, ReadWhenComplete(folder_ / *name)};
      }
      if (idle.ElapsedSeconds() >= options_.idle_timeout_s) return std::nullopt;
      Sleep();
    }
  }

 private:
  // The first image file named after the last one taken, if any.
  std::optional<std::string> NextName() {
    std::optional<std::string> next;
    std::error_code error;
    for (fs::directory_iterator it(folder_, error), end; !error && it != end; it.increment(error)) {
      const std::string name = it->path().filename().string();
      if (name.empty() || name[0] == '.' || !IsImageFile(it->path())) continue;
      if (!last_name_.empty() && name <= last_name_) {
        if (name < last_name_ && warned_.insert(name).second) {
          LOG(WARNING) << folder_.string() << ": " << name << " appeared after " << last_name_
                       << " (frames are read in name order): skipped";
        }
        continue;
      }
      if (!next || name < *next) next = name;
    }
    if (error && !fs::is_directory(folder_)) {
      ThrowError(folder_.string(), ": the watched folder is gone");
    }
    return next;
  }

  // The image, read again until it can be (a file still being written) or
  // the idle timeout passes; then the read's error is thrown.
  Bitmap ReadWhenComplete(const fs::path& path) {
    Timer waiting;
    while (true) {
      try {
        return ReadGreyImage(path);
      } catch (const Error&) {
        if (waiting.ElapsedSeconds() >= options_.idle_timeout_s) throw;
      }
      Sleep();
    }
  }

  void Sleep() const {
    std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_interval_s));
  }

  fs::path folder_;
  FolderWatchOptions options_;
  std::string last_name_;
  int64_t num_seen_ = 0;
  std::set<std::string> warned_;
};

}  // namespace

bool FolderWatchOptions::Check() const {
  CHECK_OPTION_GE(frame_step, 1);
  CHECK_OPTION_GT(idle_timeout_s, 0.0);
  CHECK_OPTION_GT(poll_interval_s, 0.0);
  return true;
}

std::unique_ptr<FrameSource> WatchFolderFrames(const fs::path& folder,
                                               const FolderWatchOptions& options) {
  ThrowIfInvalid(options, "folder watch options");
  if (!fs::is_directory(folder)) ThrowError(folder.string(), ": no such image folder");
  return std::make_unique<WatchedFolderFrames>(folder, options);
}

std::string VideoFrameName(int64_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%06lld", static_cast<long long>(index));
  return name;
}

std::unique_ptr<FrameSource> OpenVideoFrames(const fs::path& path,
                                             const VideoReaderOptions& options) {
  return std::make_unique<VideoFrames>(path, options);
}

std::unique_ptr<FrameSource> OpenFolderFrames(const fs::path& folder, int frame_step) {
  if (frame_step < 1) ThrowError("frame step must be >= 1, got ", frame_step);
  if (!fs::is_directory(folder)) ThrowError(folder.string(), ": no such image folder");
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file() && IsImageFile(entry.path())) {
      names.push_back(entry.path().filename().string());
    }
  }
  std::sort(names.begin(), names.end());
  if (names.empty()) ThrowError(folder.string(), ": no image files (png, jpg, tif, bmp)");
  std::vector<std::pair<std::string, int64_t>> selected;
  for (size_t k = 0; k < names.size(); k += static_cast<size_t>(frame_step)) {
    selected.emplace_back(names[k], static_cast<int64_t>(k));
  }
  return std::make_unique<FolderFrames>(folder, std::move(selected));
}

}  // namespace anchorloc
