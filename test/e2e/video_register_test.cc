// video_register on the test preset's query, as a user would run it: the
// query encoded as an H.264 mp4 by the real ffmpeg (and as the PNG folder),
// against the reference's own database (the query's rows removed), one
// labelled anchor; checked against the ground truth and against the stock
// chain (colmap's features and matches, anchor_register, sequential_register)
// on the same frames; and bad inputs.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iostream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "anchors/anchor_io.h"
#include "labelled_anchors.h"
#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "support/reconstruction_checks.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

class VideoRegister : public test::SharedInputsTest<VideoRegister> {
 public:
  static constexpr const char* kDirName = "video_register";

  // The reference-only database, the place list, the query as query.mp4
  // (10 frames/s, CRF 18) and the stock chain's registration.
  static bool BuildInputs() {
    data_ = test::TestPresetDataset();
    const fs::path database = Dir() / "reference.db";
    fs::copy_file(data_ / "database.db", database);
    const std::string prune =
        "create temp table q as select image_id from images where name like 'query/%'; "
        "delete from keypoints where image_id in (select image_id from q); "
        "delete from descriptors where image_id in (select image_id from q); "
        "delete from matches where pair_id / 2147483647 in (select image_id from q) or "
        "pair_id % 2147483647 in (select image_id from q); "
        "delete from two_view_geometries where pair_id / 2147483647 in (select image_id from q) "
        "or pair_id % 2147483647 in (select image_id from q); "
        "delete from images where image_id in (select image_id from q); "
        "delete from cameras where camera_id not in (select camera_id from images);";
    return Run(StrCat("sqlite3 ", Quote(database), " ", test::ShellQuote(prune))) &&
           Run(StrCat("ffmpeg -nostdin -v error -framerate 10 -i ",
                      Quote(data_ / "images" / "query" / "%06d.png"),
                      " -c:v libx264 -crf 18 -pix_fmt yuv420p ", Quote(Dir() / "query.mp4"))) &&
           Run(test::TestPresetChainCommand(data_, Dir()));
  }

  // video_register on `input` with the anchors of `anchors` (the options
  // naming them), writing `out`.
  static std::string CommandWithAnchors(const std::string& input, const std::string& anchors,
                                        const fs::path& out) {
    return StrCat(Quote(test::CommandPath("video_register")), " --reference_path ",
                  Quote(data_ / "reference"), " --database_path ", Quote(Dir() / "reference.db"),
                  " --place_image_list_path ", Quote(Dir() / "place_images.txt"), " ", input, " ",
                  anchors, " --output_path ", Quote(out),
                  " --SiftExtraction.max_num_features 1024");
  }

  // The same with one listed anchor, written beside `out`.
  static std::string Command(const std::string& input, const std::string& anchor,
                             const fs::path& out) {
    const fs::path anchors = out.string() + "_anchors.txt";
    std::ofstream(anchors) << anchor << "\n";
    return CommandWithAnchors(input, StrCat("--anchor_list_path ", Quote(anchors)), out);
  }

  // Camera-centre errors (mm) of the frames registered in `out` whose names
  // start with `prefix`, the truth's frame named by `truth_name`.
  static std::vector<double> Errors(
      const fs::path& out, const std::string& prefix,
      const std::function<std::string(const std::string&)>& truth_name) {
    return test::PositionErrors(ReadReconstruction(out), ReadReconstruction(data_ / "ground_truth"),
                                prefix, truth_name);
  }

  static inline fs::path data_;
};

constexpr const char* kFastLive = " --live 1 --VideoRegistration.live_fps 1000";

std::string QueryName(const std::string& frame_name) {
  return StrCat("query/", frame_name.substr(std::string("frame_").size()), ".png");
}

// The video: every frame registered (the issue asks 99%), none more than
// 5 mm off, the median within 0.05 mm of the stock chain's (seen: 80 of 80,
// 0.14 mm against 0.14 mm); REF_DB unchanged; OUT/database.db holds the
// frames' features for stock colmap to continue from.
TEST_F(VideoRegister, RegistersTheVideoAsTheStockChainDoes) {
  const fs::path out = Dir() / "from_video";
  const uint64_t database_hash = test::HashFile(Dir() / "reference.db");
  const test::CommandResult result = test::RunCommand(
      Command(StrCat("--video_path ", Quote(Dir() / "query.mp4")), "frame_000000", out));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(test::HashFile(Dir() / "reference.db"), database_hash);
  const std::vector<double> errors = Errors(out, "frame_", QueryName);
  ASSERT_GE(errors.size(), 79u);
  EXPECT_LE(errors.back(), 5.0);
  const std::vector<double> stock =
      test::PositionErrors(ReadReconstruction(Dir() / "registered"),
                           ReadReconstruction(data_ / "ground_truth"), "query/");
  ASSERT_EQ(stock.size(), 80u);
  EXPECT_NEAR(test::Median(errors), test::Median(stock), 0.05);
  for (const std::string file : {"trajectory.txt", "registration_log.csv", "anchor_log.csv",
                                 "anchors.txt", "frames.csv", "database.db"}) {
    EXPECT_TRUE(fs::is_regular_file(out / file)) << file;
  }
  // frames.csv: a frame a line with its time (10 frames/s).
  const std::vector<std::string> lines = ReadLines(out / "frames.csv");
  ASSERT_EQ(lines.size(), 81u);
  EXPECT_EQ(lines[1].substr(0, lines[1].find(',', 13)), "frame_000000,0");
  EXPECT_TRUE(StringStartsWith(lines[11], "frame_000010,10,1,")) << lines[11];
  // The matches computed for the frames are in it too (each frame with its
  // temporal and spatial partners).
  const size_t reference_pairs =
      Database::Open(Dir() / "reference.db").ReadVerifiedImagePairs().size();
  const size_t output_pairs = Database::Open(out / "database.db").ReadVerifiedImagePairs().size();
  EXPECT_GE(output_pairs, reference_pairs + 80) << reference_pairs << " in REF_DB";
  // Stock colmap reads the output database: the frames are in it.
  const test::CommandResult matched =
      test::RunColmap(StrCat("sequential_matcher --database_path ", Quote(out / "database.db"),
                             " --SiftMatching.use_gpu 0 --SequentialMatching.overlap 2"));
  EXPECT_EQ(matched.exit_code, 0) << matched.output;
}

// The PNG folder: the frames take the files' names.
TEST_F(VideoRegister, RegistersAnImageFolder) {
  const fs::path out = Dir() / "from_folder";
  const test::CommandResult result = test::RunCommand(
      Command(StrCat("--image_path ", Quote(data_ / "images" / "query")), "000000.png", out));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::vector<double> errors =
      Errors(out, "0", [](const std::string& name) { return "query/" + name; });
  ASSERT_GE(errors.size(), 79u);
  EXPECT_LE(errors.back(), 5.0);
}

// Anchors found by the network (anchor_detect train on the reference's
// labels, small and short: 64 px, 4 epochs, about 10 s) as the frames are
// extracted: the 3 best are frames labelled as seeing the place (seen: 75,
// 76, 77 of the 25 labelled), and every frame registers.
TEST_F(VideoRegister, DetectsItsAnchorsWithTheNetwork) {
  const fs::path labels = Dir() / "reference_labels.txt";
  std::set<std::string> labelled_frames;
  {
    std::ofstream reference_labels(labels);
    for (const AnchorLabel& label : ReadAnchorLabels(data_ / "anchor_labels.txt")) {
      if (StringStartsWith(label.name, "query/")) {
        if (label.is_anchor) labelled_frames.insert(label.name);
      } else {
        reference_labels << label.name << ' ' << (label.is_anchor ? 1 : 0) << '\n';
      }
    }
  }
  const fs::path model = Dir() / "anchor_model.pt";
  ASSERT_TRUE(
      Run(StrCat(Quote(test::CommandPath("anchor_detect")), " train --image_path ",
                 Quote(data_ / "images"), " --annotation_path ", Quote(labels), " --output_path ",
                 Quote(model), " --AnchorDetector.epochs 4 --AnchorDetector.image_size 64")))
      << *Log();
  const fs::path out = Dir() / "detected";
  const test::CommandResult result = test::RunCommand(CommandWithAnchors(
      StrCat("--video_path ", Quote(Dir() / "query.mp4")),
      StrCat("--anchor_model_path ", Quote(model), " --AnchorDetector.num_anchors 3"), out));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::vector<std::string> anchors = ReadLines(out / "anchors.txt");
  ASSERT_EQ(anchors.size(), 3u);
  size_t num_labelled = 0;
  for (const std::string& anchor : anchors)
    num_labelled += labelled_frames.count(QueryName(anchor));
  EXPECT_GE(num_labelled, 2u);
  const std::vector<double> errors = Errors(out, "frame_", QueryName);
  ASSERT_GE(errors.size(), 79u);
  EXPECT_LE(errors.back(), 5.0);

  // Live: the frames scored as they arrive (batch-norm statistics from the
  // first 32); the first scoring above 0 that registers against the place
  // is the anchor (later ones are not tried live).
  const fs::path live_out = Dir() / "detected_live";
  const test::CommandResult live = test::RunCommand(
      CommandWithAnchors(StrCat("--video_path ", Quote(Dir() / "query.mp4"), kFastLive),
                         StrCat("--anchor_model_path ", Quote(model)), live_out));
  ASSERT_EQ(live.exit_code, 0) << live.output;
  const std::vector<std::string> live_anchors = ReadLines(live_out / "anchors.txt");
  ASSERT_EQ(live_anchors.size(), 1u);
  std::cout << "live anchor: " << live_anchors[0] << "\n";
  const std::vector<double> live_errors = Errors(live_out, "frame_", QueryName);
  ASSERT_GE(live_errors.size(), 79u);
  EXPECT_LE(live_errors.back(), 5.0);
}

// Seconds (or milliseconds) in a column of latency.csv, a row per frame.
std::vector<double> LatencyColumn(const fs::path& out, size_t column) {
  std::vector<double> values;
  const std::vector<std::string> lines = ReadLines(out / "latency.csv");
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::vector<std::string> fields = StringSplit(lines[k], ",");
    values.push_back(column < fields.size() && !fields[column].empty() ? std::stod(fields[column])
                                                                       : -1.0);
  }
  return values;
}

// Poses (not comment lines) in a TUM file.
size_t NumPoses(const fs::path& path) {
  size_t num = 0;
  for (const std::string& line : ReadLines(path)) num += !line.empty() && line[0] != '#' ? 1 : 0;
  return num;
}

// Live, the video's frames arriving at 10 frames/s: each frame's pose after
// its arrival, as accurate as offline; latency.csv a row per frame (seen:
// p50 174 ms, p95 244 ms, SIFT of the upsampled frame taking about 120 ms),
// live_trajectory.txt the poses as first given.
TEST_F(VideoRegister, LiveRegistersTheVideoAsItArrives) {
  const fs::path out = Dir() / "live_video";
  const test::CommandResult result =
      test::RunCommand(Command(StrCat("--video_path ", Quote(Dir() / "query.mp4"),
                                      " --live 1 --VideoRegistration.live_fps 10"),
                               "frame_000000", out));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::vector<double> errors = Errors(out, "frame_", QueryName);
  ASSERT_GE(errors.size(), 79u);
  EXPECT_LE(errors.back(), 5.0);
  EXPECT_LT(test::Median(errors), 0.3);  // mm (offline: 0.14)
  const std::vector<double> arrival = LatencyColumn(out, 1);
  const std::vector<double> pose = LatencyColumn(out, 2);
  ASSERT_EQ(arrival.size(), 80u);
  // Frame k arrives k / 10 s after the start, never before (later by a
  // busy machine's scheduling at most).
  for (size_t k = 0; k < arrival.size(); ++k) {
    EXPECT_GE(arrival[k], 0.1 * static_cast<double>(k) - 1e-3) << k;
    EXPECT_LT(arrival[k], 0.1 * static_cast<double>(k) + 0.5) << k;
    if (pose[k] >= 0.0) {
      EXPECT_GT(pose[k], arrival[k]) << k;
    }
  }
  EXPECT_EQ(NumPoses(out / "live_trajectory.txt"), errors.size());
  EXPECT_EQ(NumPoses(out / "trajectory.txt"), errors.size());
  EXPECT_NE(result.output.find("latency p50"), std::string::npos) << result.output;
}

// Live from a folder that a camera fills (10 frames/s, each written under a
// '.' name and renamed): poses are in OUT/trajectory.txt while frames are
// still coming; the run ends when none has come for 5 s.
TEST_F(VideoRegister, LiveFollowsAGrowingFolder) {
  const fs::path folder = Dir() / "camera";
  fs::create_directories(folder);
  const fs::path out = Dir() / "live_folder";
  std::vector<fs::path> frames;
  for (const fs::directory_entry& entry : fs::directory_iterator(data_ / "images" / "query")) {
    frames.push_back(entry.path());
  }
  std::sort(frames.begin(), frames.end());
  ASSERT_EQ(frames.size(), 80u);
  std::future<test::CommandResult> run = std::async(std::launch::async, [&] {
    return test::RunCommand(Command(StrCat("--image_path ", Quote(folder),
                                           " --live 1 --VideoRegistration.live_idle_timeout_s 5"),
                                    "000000.png", out));
  });
  const auto write = [&](size_t k) {
    fs::copy_file(frames[k], folder / ".arriving.png", fs::copy_options::overwrite_existing);
    fs::rename(folder / ".arriving.png", folder / frames[k].filename());
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  };
  for (size_t k = 0; k < 70; ++k) write(k);
  // Before the last 10 frames: 20 poses out, waiting for them up to 4 s (a
  // busy machine lags; the run would end after 5 s without a frame).
  size_t num_streamed = 0;
  for (int wait = 0; wait < 40 && num_streamed < 20; ++wait) {
    if (fs::exists(out / "trajectory.txt")) num_streamed = NumPoses(out / "trajectory.txt");
    if (num_streamed < 20) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (size_t k = 70; k < frames.size(); ++k) write(k);
  const test::CommandResult result = run.get();
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_GE(num_streamed, 20u) << "poses out while frames were still coming";
  const std::vector<double> errors =
      Errors(out, "0", [](const std::string& name) { return "query/" + name; });
  ASSERT_GE(errors.size(), 79u);
  EXPECT_LE(errors.back(), 5.0);
}

// Bad inputs: a clear error naming what is wrong, a non-zero exit, and no
// output folder left behind.
TEST_F(VideoRegister, BadInputsAreErrorsAndLeaveNothing) {
  const fs::path not_video = Dir() / "not_video.mp4";
  std::ofstream(not_video) << "this is no video\n";
  const fs::path small = Dir() / "small.mp4";
  ASSERT_TRUE(Run(StrCat("ffmpeg -nostdin -v error -i ", Quote(Dir() / "query.mp4"),
                         " -vf scale=160:120 -c:v libx264 -pix_fmt yuv420p ", Quote(small))));
  const fs::path truncated = Dir() / "truncated.mp4";
  {
    const std::string bytes = ReadFileContents(Dir() / "query.mp4");
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  }
  struct Case {
    std::string input, anchor, expected;
  };
  const std::vector<Case> cases = {
      {StrCat("--video_path ", Quote(not_video)), "frame_000000", "cannot open the video"},
      {StrCat("--video_path ", Quote(truncated)), "frame_000000", truncated.string()},
      {StrCat("--video_path ", Quote(small)), "frame_000000", "no camera of the reference"},
      {StrCat("--video_path ", Quote(Dir() / "query.mp4")), "frame_999999",
       "anchor frame_999999 is not one of the frames"},
      {StrCat("--image_path ", Quote(Dir() / "no_such_folder")), "000000.png",
       "no such image folder"},
      // Live: the video fails after poses were streamed into OUT, which goes.
      // (At 1000 frames/s, not the video's 10.)
      {StrCat("--video_path ", Quote(truncated), kFastLive), "frame_000000", truncated.string()},
      {StrCat("--video_path ", Quote(not_video), kFastLive), "frame_000000",
       "cannot open the video"},
      {StrCat("--image_path ", Quote(Dir() / "no_such_folder"), kFastLive), "000000.png",
       "no such image folder"},
      {StrCat("--video_path ", Quote(Dir() / "query.mp4"), kFastLive), "frame_999999",
       "no anchor was registered among the 80 frames (0 tried)"},
  };
  for (size_t k = 0; k < cases.size(); ++k) {
    const fs::path out = Dir() / StrCat("bad_", k);
    const test::CommandResult result =
        test::RunCommand(Command(cases[k].input, cases[k].anchor, out));
    EXPECT_NE(result.exit_code, 0) << cases[k].input;
    EXPECT_NE(result.output.find(cases[k].expected), std::string::npos) << cases[k].input << ":\n"
                                                                        << result.output;
    EXPECT_FALSE(fs::exists(out)) << out;
    for (const fs::directory_entry& entry : fs::directory_iterator(Dir())) {
      EXPECT_EQ(entry.path().filename().string().find(StrCat("bad_", k, ".")), std::string::npos)
          << "left behind: " << entry.path();
    }
  }
}

}  // namespace
}  // namespace anchorloc
