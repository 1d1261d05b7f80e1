// scripts/localize_images.sh as a user runs it on their own images: the
// first reference pass of a 14-frame render as the reference, its query pass
// as the query, the calibrated intrinsics given; and the bad inputs it must
// refuse with a clear message.
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "eval/trajectory_evaluation.h"
#include "eval/trajectory_io.h"
#include "image/png_io.h"
#include "scene/reconstruction_io.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

class LocalizeImages : public test::SharedInputsTest<LocalizeImages> {
 public:
  static constexpr const char* kDirName = "localize_images";

  static bool BuildInputs() {
    return Run(test::SmallInspectionCommand(Dir() / "DATA", "--num_frames 14"));
  }

  // The script with `arguments`, our commands from this build.
  static test::CommandResult Localize(const std::string& arguments) {
    return test::RunCommand(StrCat(
        "ANCHORLOC_BIN=", Quote(test::CommandPath("anchor_register").parent_path()), " bash ",
        Quote(test::SourceRoot() / "scripts" / "localize_images.sh"), " ", arguments));
  }

  // The true intrinsics, as --camera_params takes them ("f,cx,cy,k").
  static std::string CameraParams() {
    const Reconstruction truth = ReadReconstruction(Dir() / "DATA" / "ground_truth");
    const Camera& camera = truth.GetCamera(truth.GetImage(truth.ImageIds().front()).camera_id);
    std::string params;
    for (const double value : camera.params) params += StrCat(params.empty() ? "" : ",", value);
    return params;
  }

  static std::string Images(const std::string& pass) {
    return Quote(Dir() / "DATA" / "images" / pass);
  }
};

TEST_F(LocalizeImages, LocalizesTheQueryAgainstAReferenceOfItsOwn) {
  const fs::path out = Dir() / "out";
  const test::CommandResult result = Localize(
      StrCat("--reference_image_path ", Images("db1"), " --query_image_path ", Images("query"),
             " --output_path ", Quote(out), " --camera_params ", CameraParams()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* file : {"reference/images.bin", "registered/images.bin",
                           "registered/registration_log.csv", "report.txt", "timings.txt"}) {
    EXPECT_TRUE(fs::is_regular_file(out / file)) << file;
  }
  for (const auto& entry : fs::directory_iterator(Dir())) {
    EXPECT_EQ(entry.path().filename().string().find("out.tmp-"), std::string::npos);
  }
  // The reference is colmap's own frame: errors after a sim3 alignment to the
  // truth, as for any mapper reference.
  const Trajectory truth = ReadTrajectory(Dir() / "DATA" / "ground_truth");
  const std::vector<std::string> query = ReadLines(out / "query_images.txt");
  ASSERT_EQ(query.size(), 14u);
  EvaluationOptions options;
  options.alignment = AlignmentType::kSim3;
  const EstimateEvaluation evaluation =
      EvaluateEstimate(truth, ReadTrajectory(out / "registered"),
                       SelectEvaluationFrames(truth, query, {}), options, "localize_images");
  // Seen: 14 of 14 registered, median 0.10 mm.
  EXPECT_GE(evaluation.summary.num_registered, 12u);
  EXPECT_LT(evaluation.summary.median_position_error_mm, 0.5);
  EXPECT_EQ(evaluation.summary.num_wrong, 0u);
  EXPECT_NE(ReadFileContents(out / "report.txt").find("query: "), std::string::npos);

  // An existing output is kept unless --overwrite 1.
  const test::CommandResult again =
      Localize(StrCat("--reference_image_path ", Images("db1"), " --query_image_path ",
                      Images("query"), " --output_path ", Quote(out)));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("exists; remove it or pass --overwrite 1"), std::string::npos)
      << again.output;
}

TEST_F(LocalizeImages, BadInputsGetClearErrors) {
  const fs::path empty = Dir() / "empty";
  fs::create_directories(empty);
  const std::string out = Quote(Dir() / "bad_out");
  const test::CommandResult no_images =
      Localize(StrCat("--reference_image_path ", Quote(empty), " --query_image_path ",
                      Images("query"), " --output_path ", out));
  EXPECT_NE(no_images.exit_code, 0);
  EXPECT_NE(no_images.output.find("holds no image (.jpg, .png, .tif)"), std::string::npos)
      << no_images.output;
  const test::CommandResult bad_model =
      Localize(StrCat("--reference_image_path ", Images("db1"), " --query_image_path ",
                      Images("query"), " --output_path ", out, " --camera_model PINHOL"));
  EXPECT_NE(bad_model.exit_code, 0);
  EXPECT_NE(bad_model.output.find("--camera_model 'PINHOL' is not a colmap 3.8 camera model"),
            std::string::npos)
      << bad_model.output;
  EXPECT_FALSE(fs::exists(Dir() / "bad_out"));

  // A query that sees nothing of the reference (noise): the step that fails
  // is named, with the reason and the command to run it again.
  const fs::path noise = Dir() / "noise";
  fs::create_directories(noise);
  std::mt19937 rng(5);
  for (int k = 0; k < 3; ++k) {
    Bitmap bitmap(320, 240, 1);
    for (uint8_t& value : bitmap.data) value = static_cast<uint8_t>(rng() % 256);
    WritePng(bitmap, noise / StrCat("noise_", k, ".png"));
  }
  const test::CommandResult unrelated =
      Localize(StrCat("--reference_image_path ", Images("db1"), " --query_image_path ",
                      Quote(noise), " --output_path ", out, " --camera_params ", CameraParams()));
  EXPECT_NE(unrelated.exit_code, 0);
  EXPECT_NE(unrelated.output.find("localize_images.sh: step '"), std::string::npos)
      << unrelated.output;
  EXPECT_NE(unrelated.output.find("to run it again: "), std::string::npos) << unrelated.output;
  EXPECT_FALSE(fs::exists(Dir() / "bad_out"));
}

}  // namespace
}  // namespace anchorloc
