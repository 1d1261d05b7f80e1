// docs/usage.md's `sh` blocks run as written: extracted in page order and run
// by bash (-e, pipefail) from the folder that holds DATA, a 14-frame render
// of the test preset, with our commands on PATH as an installed user has
// them. The page cannot rot without this test failing.
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "scene/reconstruction_io.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

// The contents of the page's ```sh fenced blocks, in order.
std::vector<std::string> ShellBlocks(const fs::path& page) {
  std::vector<std::string> blocks;
  std::string* block = nullptr;
  for (const std::string& line : ReadLines(page)) {
    if (block == nullptr && line == "```sh") {
      block = &blocks.emplace_back();
    } else if (block != nullptr && line == "```") {
      block = nullptr;
    } else if (block != nullptr) {
      *block += line + "\n";
    }
  }
  if (block != nullptr) ThrowError(page.string(), ": a ```sh block is not closed");
  return blocks;
}

// reference_positions.txt for the page's model_aligner step: the true camera
// centre of every reference (db1, db2) image, as a user's robot would give it.
void WriteReferencePositions(const fs::path& ground_truth, const fs::path& path) {
  const Reconstruction truth = ReadReconstruction(ground_truth);
  std::ofstream stream(path);
  stream.precision(17);
  for (const image_t id : truth.ImageIds()) {
    const Image& image = truth.GetImage(id);
    if (!StringStartsWith(image.name, "db1/") && !StringStartsWith(image.name, "db2/")) continue;
    const Eigen::Vector3d center = image.cam_from_world.Inverse().translation;
    stream << image.name << ' ' << center.x() << ' ' << center.y() << ' ' << center.z() << '\n';
  }
}

TEST(UsageDoc, ShellBlocksRunAsWritten) {
  const std::vector<std::string> blocks = ShellBlocks(test::SourceRoot() / "docs" / "usage.md");
  // Features and matches, the reference, anchors, anchor_register,
  // sequential_register, evaluation, video_register.
  ASSERT_GE(blocks.size(), 7u);
  test::TempDir dir("usage_doc");
  std::string log;
  ASSERT_TRUE(test::RunLogged(test::SmallInspectionCommand(dir / "DATA", "--num_frames 14"), &log))
      << log;
  WriteReferencePositions(dir / "DATA" / "ground_truth", dir / "reference_positions.txt");
  std::string script = StrCat("set -euo pipefail\nexport PATH=",
                              test::Quote(test::CommandPath("anchor_register").parent_path()),
                              ":\"$PATH\"\ncd ", test::Quote(dir.path()), "\n");
  for (const std::string& block : blocks) script += block;
  std::ofstream(dir / "usage.sh") << script;
  const test::CommandResult result = test::RunCommand("bash " + test::Quote(dir / "usage.sh"));
  ASSERT_EQ(result.exit_code, 0) << result.output;

  // What the page says the chain leaves: the reference in the truth's frame
  // (model_aligner), the registered frames, the evaluation report.
  const Reconstruction registered = ReadReconstruction(dir / "DATA" / "registered");
  size_t num_query = 0;
  for (const image_t id : registered.ImageIds()) {
    num_query += StringStartsWith(registered.GetImage(id).name, "query/") ? 1 : 0;
  }
  const size_t num_frames = ReadLines(dir / "frames.txt").size();
  EXPECT_EQ(num_frames, 14u);
  EXPECT_GE(num_query * 10, num_frames * 8) << num_query << " of " << num_frames;
  EXPECT_TRUE(fs::is_regular_file(dir / "DATA" / "evaluation" / "metrics.json"));
  // The rendered truth agrees with colmap's matches of its images (the
  // truth model's cameras; 0.06 px median when written): every truth frame
  // with a verified pair is checked, and none disagrees.
  const std::string json = ReadFileContents(dir / "DATA" / "evaluation" / "metrics.json");
  EXPECT_NE(json.find("\"truth_check\": {"), std::string::npos) << json;
  EXPECT_NE(json.find("\"disagreeing_frames\": []"), std::string::npos) << json;
  EXPECT_EQ(json.find("\"num_pairs\": 0,"), std::string::npos) << json;
  // Section 8: video_register from the mp4, frames named frame_NNNNNN.
  const Reconstruction from_video = ReadReconstruction(dir / "DATA" / "video_registered");
  size_t num_video_frames = 0;
  for (const image_t id : from_video.ImageIds()) {
    num_video_frames += StringStartsWith(from_video.GetImage(id).name, "frame_") ? 1 : 0;
  }
  EXPECT_GE(num_video_frames * 10, num_frames * 8) << num_video_frames << " of " << num_frames;
  // Live: the poses as first given, a frame a line after the header.
  size_t num_live = 0;
  for (const std::string& line : ReadLines(dir / "DATA" / "video_live" / "live_trajectory.txt")) {
    num_live += StringStartsWith(line, "frame_") ? 1 : 0;
  }
  EXPECT_GE(num_live * 10, num_frames * 8) << num_live << " of " << num_frames;
  EXPECT_NE(result.output.find("Registered images: "), std::string::npos) << result.output;
}

}  // namespace
}  // namespace anchorloc
