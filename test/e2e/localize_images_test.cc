// scripts/localize_images.sh as a user runs it on their own images: the
// first reference pass of a 14-frame render as the reference, its query pass
// as the query, the calibrated intrinsics given; anchors from the first query
// image and from the CNN trained on labelled reference images; that output
// as a REF_DIR for a video of the query (--reference_dir, --video_path); and
// the bad inputs it must refuse with a clear message.
#include <fstream>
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

  // The query frames of `out` evaluated against the truth after a sim3
  // alignment (the reference is colmap's own frame, as any mapper model).
  static EstimateSummary Evaluate(const fs::path& out) {
    const Trajectory truth = ReadTrajectory(Dir() / "DATA" / "ground_truth");
    const std::vector<std::string> query = ReadLines(out / "query_images.txt");
    EXPECT_EQ(query.size(), 14u);
    EvaluationOptions options;
    options.alignment = AlignmentType::kSim3;
    return EvaluateEstimate(truth, ReadTrajectory(out / "registered"),
                            SelectEvaluationFrames(truth, query, {}), options, "localize_images")
        .summary;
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
  const EstimateSummary summary = Evaluate(out);
  // Seen: 14 of 14 registered, median 0.10 mm.
  EXPECT_GE(summary.num_registered, 12u);
  EXPECT_LT(summary.median_position_error_mm, 0.5);
  EXPECT_EQ(summary.num_wrong, 0u);
  EXPECT_NE(ReadFileContents(out / "report.txt").find("query: "), std::string::npos);

  // An existing output is kept unless --overwrite 1.
  const test::CommandResult again =
      Localize(StrCat("--reference_image_path ", Images("db1"), " --query_image_path ",
                      Images("query"), " --output_path ", Quote(out)));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("exists; remove it or pass --overwrite 1"), std::string::npos)
      << again.output;
}

// --anchors detected: anchor_detect train on the labels, predict on the query,
// the images labelled 1 as the place images. Every frame of this short render
// sees the insert point, so the labels (the first half of the pass) only
// exercise the chain; how well the CNN detects is anchors/'s to test.
TEST_F(LocalizeImages, AnchorsFromACnnTrainedOnLabelledReferenceImages) {
  const fs::path labels = Dir() / "labels.txt";
  {
    std::ofstream file(labels);
    for (int k = 0; k < 14; ++k)
      file << StrCat(k < 10 ? "00000" : "0000", k, ".png ", k < 7 ? 1 : 0, "\n");
  }
  const fs::path out = Dir() / "detected";
  const test::CommandResult result = Localize(StrCat(
      "--reference_image_path ", Images("db1"), " --query_image_path ", Images("query"),
      " --output_path ", Quote(out), " --camera_params ", CameraParams(),
      " --anchors detected --anchor_label_path ", Quote(labels),
      " --AnchorDetector.epochs 4 --AnchorDetector.image_size 64 --AnchorDetector.num_anchors 3"));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(fs::is_regular_file(out / "anchor_model.pt"));
  EXPECT_EQ(ReadLines(out / "anchor_detection" / "scores.csv").size(), 15u) << "header + 14";
  const std::vector<std::string> anchors = ReadLines(out / "anchors.txt");
  ASSERT_EQ(anchors.size(), 3u);
  for (const std::string& anchor : anchors) EXPECT_TRUE(StringStartsWith(anchor, "query/"));
  EXPECT_EQ(ReadLines(out / "place_images.txt").size(), 7u);
  const std::string timings = ReadFileContents(out / "timings.txt");
  EXPECT_NE(timings.find("anchor_train "), std::string::npos) << timings;
  EXPECT_NE(timings.find("anchor_detect "), std::string::npos) << timings;
  const EstimateSummary summary = Evaluate(out);
  EXPECT_GE(summary.num_registered, 12u);
  EXPECT_LT(summary.median_position_error_mm, 0.5);
  EXPECT_EQ(summary.num_wrong, 0u);

  // That output is a REF_DIR: a video of the query pass, every second frame,
  // localized against it with its model, CNN and place images.
  const fs::path video = Dir() / "query.mp4";
  ASSERT_EQ(test::RunCommand(StrCat("ffmpeg -nostdin -v error -framerate 10 -i ",
                                    Quote(Dir() / "DATA" / "images" / "query" / "%06d.png"),
                                    " -c:v libx264 -crf 18 -pix_fmt yuv420p ", Quote(video)))
                .exit_code,
            0);
  const uint64_t database_hash = test::HashFile(out / "database.db");
  // The reference's own query images are named as this folder's would be.
  const test::CommandResult clash =
      Localize(StrCat("--reference_dir ", Quote(out), " --query_image_path ", Images("query"),
                      " --output_path ", Quote(Dir() / "clash")));
  EXPECT_NE(clash.exit_code, 0);
  EXPECT_NE(clash.output.find("already holds images named as the query (query/000000.png"),
            std::string::npos)
      << clash.output;
  const fs::path from_video = Dir() / "from_video";
  const test::CommandResult again = Localize(StrCat(
      "--reference_dir ", Quote(out), " --video_path ", Quote(video), " --frame_step 2",
      " --output_path ", Quote(from_video), " --anchors detected --AnchorDetector.num_anchors 2"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(test::HashFile(out / "database.db"), database_hash);
  const std::vector<std::string> times = ReadLines(from_video / "frame_times.txt");
  ASSERT_EQ(times.size(), 7u);
  EXPECT_EQ(times[1], "query/frame_000001.png 0.2");
  // Frame K of the video is query frame 2K; the reference is the one above,
  // in colmap's frame, so aligned by a similarity as there.
  const Trajectory estimate = ReadTrajectory(from_video / "registered" / "trajectory.txt");
  Trajectory renamed;
  std::vector<std::string> frames;
  for (const std::string& name : estimate.Names()) {
    const int k = std::stoi(name.substr(name.find("frame_") + 6, 6));
    frames.push_back(StrCat("query/0000", 2 * k < 10 ? "0" : "", 2 * k, ".png"));
    renamed.Add(frames.back(), *estimate.Find(name));
  }
  EvaluationOptions options;
  options.alignment = AlignmentType::kSim3;
  const EstimateSummary video_summary =
      EvaluateEstimate(ReadTrajectory(Dir() / "DATA" / "ground_truth"), renamed, frames, options,
                       "from_video")
          .summary;
  // Seen: 7 of 7, median 0.1 mm.
  EXPECT_GE(video_summary.num_registered, 6u);
  EXPECT_LT(video_summary.median_position_error_mm, 0.5);
  EXPECT_EQ(video_summary.num_wrong, 0u);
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

  // --anchors detected without what it needs, or with labels or options that
  // cannot be right: refused before any step runs.
  const fs::path labels = Dir() / "bad_labels.txt";
  std::ofstream(labels) << "000001.png 0\nnot_there.png 1\n";
  const fs::path negatives = Dir() / "negative_labels.txt";
  std::ofstream(negatives) << "000001.png 0\n";
  const std::string base = StrCat("--reference_image_path ", Images("db1"), " --query_image_path ",
                                  Images("query"), " --output_path ", out);
  const std::vector<std::pair<std::string, std::string>> detected_cases = {
      {" --anchors detected", "--anchors detected needs --anchor_label_path (to train) or"},
      {" --anchors detected --anchor_model_path " + Quote(Dir() / "none.pt"), "is not a file"},
      {" --anchors detected --anchor_label_path " + Quote(labels), "names images that are not in"},
      {" --anchors detected --anchor_label_path " + Quote(negatives),
       "labels no image 1 (seeing the place)"},
      {" --anchors detected --anchor_model_path " + Quote(labels) + " --AnchorDetector.epoch 3",
       "--AnchorDetector.epoch is an option of neither"},
      {" --anchor_label_path " + Quote(labels), "need --anchors detected"},
      {" --anchors seen", "--anchors 'seen': 'first' or 'detected'"},
      // The inputs of the other modes, and the options passed to colmap.
      {" --reference_dir " + Quote(Dir()), "--reference_image_path and --reference_dir exclude"},
      {" --video_path " + Quote(labels), "--query_image_path and --video_path exclude each other"},
      {" --frame_step 0", "--frame_step '0': a positive integer"},
      {" --SiftExtraction.max_features 100",
       "--SiftExtraction.max_features is not an option of colmap feature_extractor"},
      {" --SiftExtraction.num_threads 4", "--SiftExtraction.num_threads is set by this script"},
      {" --SiftMatching.max_trials 5", "--SiftMatching.max_trials is not an option of colmap"},
  };
  for (const auto& [arguments, message] : detected_cases) {
    const test::CommandResult refused = Localize(base + arguments);
    EXPECT_NE(refused.exit_code, 0) << arguments;
    EXPECT_NE(refused.output.find(message), std::string::npos) << arguments << refused.output;
  }
  EXPECT_FALSE(fs::exists(Dir() / "bad_out"));
  // A REF_DIR without its database, and a video that is not there.
  const test::CommandResult no_database = Localize(StrCat(
      "--reference_dir ", Quote(empty), " --video_path ", Quote(labels), " --output_path ", out));
  EXPECT_NE(no_database.exit_code, 0);
  EXPECT_NE(no_database.output.find("has no database.db (see docs/batch.md"), std::string::npos)
      << no_database.output;
  const test::CommandResult no_video =
      Localize(StrCat("--reference_image_path ", Images("db1"), " --video_path ",
                      Quote(Dir() / "none.mp4"), " --output_path ", out));
  EXPECT_NE(no_video.exit_code, 0);
  EXPECT_NE(no_video.output.find("none.mp4 is not a file"), std::string::npos) << no_video.output;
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
