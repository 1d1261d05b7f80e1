#include "video/frame_source.h"

#include <algorithm>
#include <cstdio>

#include "image/bitmap_ops.h"
#include "util/error.h"
#include "util/string.h"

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

}  // namespace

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
