// The live inputs: a folder watched as a camera fills it, and the feed that
// hands frames over as they arrive.
#include "video/live_feed.h"

#include <chrono>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "image/png_io.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/string.h"
#include "util/timer.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

// A 4 x 3 image of one grey level, written under a '.' name and renamed to
// `name`, as a camera should write its frames.
void WriteFrame(const fs::path& folder, const std::string& name, uint8_t level) {
  Bitmap bitmap(4, 3, 1);
  bitmap.data.assign(bitmap.data.size(), level);
  WritePng(bitmap, folder / ".arriving.png");
  fs::rename(folder / ".arriving.png", folder / name);
}

FolderWatchOptions FastWatch() {
  FolderWatchOptions options;
  options.idle_timeout_s = 0.5;
  options.poll_interval_s = 0.005;
  return options;
}

// Files appearing one after another are read in name order as they come; a
// file named before the last one read is skipped, '.' files and non-images
// are never frames; the source ends once nothing new came for the timeout.
TEST(WatchFolderFrames, ReadsFilesAsTheyAppearInNameOrder) {
  const test::TempDir dir("watch_folder");
  WriteFrame(dir.path(), "0001.png", 1);
  std::thread camera([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    WriteFrame(dir.path(), "0002.png", 2);
    std::ofstream(dir.path() / "notes.txt") << "not a frame\n";
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    WriteFrame(dir.path(), "0003.png", 3);
  });
  const std::unique_ptr<FrameSource> source = WatchFolderFrames(dir.path(), FastWatch());
  std::vector<std::string> names;
  std::vector<int> levels;
  const Timer timer;
  while (std::optional<SourceFrame> frame = source->Next()) {
    names.push_back(frame->name);
    levels.push_back(frame->grey.At(0, 0));
    // Late, and before the last: skipped.
    if (frame->name == "0003.png") WriteFrame(dir.path(), "0000.png", 9);
  }
  camera.join();
  EXPECT_EQ(names, (std::vector<std::string>{"0001.png", "0002.png", "0003.png"}));
  EXPECT_EQ(levels, (std::vector<int>{1, 2, 3}));
  // 0.2 s of frames and the 0.5 s timeout (and up to 2 s more on a busy
  // machine).
  EXPECT_LT(timer.ElapsedSeconds(), 2.7);
  EXPECT_GE(timer.ElapsedSeconds(), 0.7);
}

TEST(WatchFolderFrames, TakesEveryStepthNewFile) {
  const test::TempDir dir("watch_folder_step");
  for (const char* name : {"a.png", "b.png", "c.png", "d.png", "e.png"}) {
    WriteFrame(dir.path(), name, 0);
  }
  FolderWatchOptions options = FastWatch();
  options.frame_step = 2;
  const std::unique_ptr<FrameSource> source = WatchFolderFrames(dir.path(), options);
  std::vector<std::string> names;
  std::vector<int64_t> indices;
  while (std::optional<SourceFrame> frame = source->Next()) {
    names.push_back(frame->name);
    indices.push_back(frame->index);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"a.png", "c.png", "e.png"}));
  EXPECT_EQ(indices, (std::vector<int64_t>{0, 2, 4}));
}

// A file that never becomes a readable image is an error naming it, once
// the timeout has passed; a missing folder and bad options are errors.
TEST(WatchFolderFrames, UnreadableFilesAndMissingFoldersAreErrors) {
  const test::TempDir dir("watch_folder_bad");
  std::ofstream(dir.path() / "0001.png") << "half a png";
  const std::unique_ptr<FrameSource> source = WatchFolderFrames(dir.path(), FastWatch());
  try {
    source->Next();
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("0001.png"), std::string::npos) << error.what();
  }
  EXPECT_THROW(WatchFolderFrames(dir.path() / "missing", FastWatch()), Error);
  FolderWatchOptions no_timeout = FastWatch();
  no_timeout.idle_timeout_s = 0.0;
  EXPECT_THROW(WatchFolderFrames(dir.path(), no_timeout), Error);
}

// A full folder fed at 20 frames/s: frame k arrives k / 20 s after the
// start, in order; nothing is there before it arrives.
TEST(LiveFeed, ReleasesFramesAtTheCameraRate) {
  const test::TempDir dir("live_feed");
  for (int k = 0; k < 10; ++k) WriteFrame(dir.path(), StrCat("f", k, ".png"), k);
  LiveFeed feed(OpenFolderFrames(dir.path(), 1), 20.0);
  std::vector<double> arrivals;
  size_t num_early_misses = 0;
  while (true) {
    std::optional<ArrivedFrame> frame = feed.Next(/*wait=*/false);
    if (!frame) {
      if (feed.Ended()) break;
      ++num_early_misses;
      frame = feed.Next(/*wait=*/true);
      if (!frame) break;
    }
    EXPECT_EQ(frame->frame.grey.At(0, 0), arrivals.size());
    arrivals.push_back(frame->arrival_s);
  }
  ASSERT_EQ(arrivals.size(), 10u);
  for (size_t k = 0; k < arrivals.size(); ++k) {
    EXPECT_GE(arrivals[k], 0.05 * static_cast<double>(k) - 1e-3) << k;
    // Late by a busy machine's scheduling at most.
    EXPECT_LT(arrivals[k], 0.05 * static_cast<double>(k) + 0.5) << k;
  }
  EXPECT_GE(num_early_misses, 5u);  // asked before they arrived
  EXPECT_TRUE(feed.Ended());
  EXPECT_FALSE(feed.Next(/*wait=*/true));
}

// The source's error comes after the frames read before it, in their place.
TEST(LiveFeed, RethrowsTheSourcesErrorAfterTheFramesBeforeIt) {
  const test::TempDir dir("live_feed_error");
  WriteFrame(dir.path(), "a.png", 1);
  std::ofstream(dir.path() / "b.png") << "not a png";
  LiveFeed feed(OpenFolderFrames(dir.path(), 1), 0.0);
  const std::optional<ArrivedFrame> first = feed.Next(/*wait=*/true);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->frame.name, "a.png");
  EXPECT_THROW(feed.Next(/*wait=*/true), Error);
  // Thrown once: then the feed has ended.
  EXPECT_TRUE(feed.Ended());
  EXPECT_FALSE(feed.Next(/*wait=*/true));
}

}  // namespace
}  // namespace anchorloc
