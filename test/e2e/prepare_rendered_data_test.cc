// scripts/prepare_rendered_data.sh: the folder it writes holds the rendered
// query pass, its exact poses and camera as synthesize_inspection's ground
// truth gives them, and the scene file that renders it again; a folder
// present is kept; bad arguments write nothing.
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "eval/trajectory.h"
#include "eval/trajectory_io.h"
#include "geometry/rigid3.h"
#include "scene/camera_models.h"
#include "scene/reconstruction.h"
#include "scene/reconstruction_io.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

constexpr int kNumFrames = 7;

test::CommandResult PrepareRenderedData(const fs::path& output, const std::string& options) {
  const fs::path build_dir = test::CommandPath("synthesize_inspection").parent_path().parent_path();
  return test::RunCommand(StrCat(
      "bash ", Quote(test::SourceRoot() / "scripts" / "prepare_rendered_data.sh"),
      " --output_path ", Quote(output), " --build_dir ", Quote(build_dir), " ", options, " 2>&1"));
}

TEST(PrepareRenderedData, WritesTheQueryPassAtItsRenderedPoses) {
  test::TempDir dir("prepare_rendered_data");
  const std::string options =
      StrCat("--seeds 4 --num_frames ", kNumFrames, " --width 160 --height 120 --reference_step 2");
  const test::CommandResult result = PrepareRenderedData(dir / "data", options);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const fs::path folder = dir / "data" / "rendered-s4";
  EXPECT_EQ(ReadLines(folder / "benchmark.txt"), std::vector<std::string>{"reference_step = 2"});
  EXPECT_FALSE(fs::exists(folder / "render"));

  // The scene file renders the same pass again, with its ground truth.
  const test::CommandResult render = test::RunCommand(
      StrCat(Quote(test::CommandPath("synthesize_inspection")), " --scene_path ",
             Quote(folder / "scene.txt"), " --output_path ", Quote(dir / "again"), " 2>&1"));
  ASSERT_EQ(render.exit_code, 0) << render.output;
  const Reconstruction truth = ReadReconstruction(dir / "again" / "ground_truth");
  const Trajectory written = ReadTrajectory(folder / "ground_truth.txt");
  ASSERT_EQ(written.Size(), static_cast<size_t>(kNumFrames));
  for (int i = 0; i < kNumFrames; ++i) {
    const std::string name = StrCat("00000", i, ".png");
    SCOPED_TRACE(name);
    const Image* image = truth.FindImageWithName("query/" + name);
    ASSERT_NE(image, nullptr);
    const Rigid3d* cam_from_world = written.Find(name);
    ASSERT_NE(cam_from_world, nullptr);
    // 12 decimals of the quaternion, 9 of the centre (mm): tolerances 1e-9
    // on the rotation matrix, 1e-7 mm on the centre.
    EXPECT_LT((cam_from_world->rotation.toRotationMatrix() -
               image->cam_from_world.rotation.toRotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9);
    EXPECT_LT((ProjectionCenter(*cam_from_world) - ProjectionCenter(image->cam_from_world)).norm(),
              1e-7);
    EXPECT_EQ(test::HashFile(folder / "images" / name),
              test::HashFile(dir / "again" / "images" / "query" / name));
    if (i == 0) {
      const Camera& camera = truth.GetCamera(image->camera_id);
      const std::string expected =
          StrCat(CameraModelName(camera.model_id), ' ', camera.width, ' ', camera.height);
      const std::vector<std::string> line = SplitWhitespace(ReadLines(folder / "camera.txt")[0]);
      ASSERT_EQ(line.size(), 3 + camera.params.size());
      EXPECT_EQ(StrCat(line[0], ' ', line[1], ' ', line[2]), expected);
      for (size_t p = 0; p < camera.params.size(); ++p) {
        EXPECT_DOUBLE_EQ(std::stod(line[3 + p]), camera.params[p]) << p;
      }
    }
  }
  // The quaternions are written with qw >= 0.
  for (const std::string& line : ReadLines(folder / "ground_truth.txt")) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = SplitWhitespace(line);
    ASSERT_EQ(fields.size(), 8u) << line;
    EXPECT_GE(std::stod(fields[7]), 0.0) << line;
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(folder / "images"), fs::directory_iterator()),
            kNumFrames);

  // Again: the folder present is kept as it is.
  const uint64_t truth_hash = test::HashFile(folder / "ground_truth.txt");
  const test::CommandResult again =
      PrepareRenderedData(dir / "data", "--seeds 4 --num_frames 9 --width 160 --height 120");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("exists, skipped"), std::string::npos) << again.output;
  EXPECT_EQ(test::HashFile(folder / "ground_truth.txt"), truth_hash);
  EXPECT_EQ(ReadLines(folder / "benchmark.txt"), std::vector<std::string>{"reference_step = 2"});
}

TEST(PrepareRenderedData, RefusesBadArgumentsAndWritesNothing) {
  test::TempDir dir("prepare_rendered_data_bad");
  for (const char* options : {"--seeds 1,x", "--num_frames 3 --reference_step 3", "--width 0",
                              "--overwrite 2", "--frames 5"}) {
    SCOPED_TRACE(options);
    const test::CommandResult result = PrepareRenderedData(dir / "data", options);
    EXPECT_EQ(result.exit_code, 2) << result.output;
    EXPECT_NE(result.output.find("prepare_rendered_data.sh: "), std::string::npos) << result.output;
    EXPECT_FALSE(fs::exists(dir / "data"));
  }
  // A value synthesize_inspection refuses: its message, no sequence, no
  // temporary folder.
  const test::CommandResult result =
      PrepareRenderedData(dir / "data", "--seeds 2 --num_frames 5 --texture_contrast -1");
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.output.find("texture_contrast"), std::string::npos) << result.output;
  ASSERT_TRUE(fs::exists(dir / "data"));
  EXPECT_TRUE(fs::is_empty(dir / "data"));
}

}  // namespace
}  // namespace anchorloc
