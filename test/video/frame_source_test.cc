#include "video/frame_source.h"

#include <fstream>

#include <gtest/gtest.h>

#include "image/png_io.h"
#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

TEST(VideoFrameName, IsFrameAndSixDigits) {
  EXPECT_EQ(VideoFrameName(0), "frame_000000");
  EXPECT_EQ(VideoFrameName(123456), "frame_123456");
  EXPECT_EQ(VideoFrameName(1234567), "frame_1234567");
}

// A folder's image files in name order, every 2nd from the first, with
// their positions among the images; other files are not frames.
TEST(OpenFolderFrames, GivesTheImagesByNameWithTheirPositions) {
  const test::TempDir dir("frame_source");
  for (const char* name : {"b.png", "a.png", "c.PNG", "d.png"}) {
    Bitmap bitmap(4, 3, 1);
    bitmap.data.assign(bitmap.data.size(), static_cast<uint8_t>(name[0]));
    WritePng(bitmap, dir.path() / name);
  }
  std::ofstream(dir.path() / "notes.txt") << "not a frame\n";
  const std::unique_ptr<FrameSource> source = OpenFolderFrames(dir.path(), 2);
  std::vector<std::string> names;
  std::vector<int64_t> indices;
  while (std::optional<SourceFrame> frame = source->Next()) {
    names.push_back(frame->name);
    indices.push_back(frame->index);
    EXPECT_EQ(frame->time_s, -1.0);
    ASSERT_EQ(frame->grey.width, 4);
    EXPECT_EQ(frame->grey.At(0, 0), static_cast<uint8_t>(frame->name[0]));
  }
  EXPECT_EQ(names, (std::vector<std::string>{"a.png", "c.PNG"}));
  EXPECT_EQ(indices, (std::vector<int64_t>{0, 2}));
}

TEST(OpenFolderFrames, MissingOrEmptyFoldersAreErrors) {
  const test::TempDir dir("frame_source_empty");
  EXPECT_THROW(OpenFolderFrames(dir.path(), 1), Error);
  EXPECT_THROW(OpenFolderFrames(dir.path() / "missing", 1), Error);
  EXPECT_THROW(OpenFolderFrames(dir.path(), 0), Error);
}

}  // namespace
}  // namespace anchorloc
