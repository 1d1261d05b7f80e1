// Issue #16's stresses, end to end: synthesize_inspection --preset
// test_faint_dash (a 1.5 s dash, three times as fast with a 0.08 s shutter,
// among swirlers that differ only by faint noise), its colmap reference, the
// first 5 labelled query frames as anchors and sequential_register, with
// contradicted tracks put on trial (the default) and without. On one
// reference build, without the trial a relocalisation after the dash landed
// one swirler off and tracking stayed there for 10 frames, and the trial
// moved them back (docs/benchmark.md section 6). colmap's reference differs
// from build to build and another build did not go wrong at all, so the test
// asks the outcome, not the failure: no frame off, and no fewer frames.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "e2e/labelled_anchors.h"
#include "scene/reconstruction_io.h"
#include "sfm/registration_log.h"
#include "support/reconstruction_checks.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

// The anchor_register command of a stress: the anchors (anchors.txt,
// place_images.txt in `dir`) against the rendered dataset's reference, into
// dir/augmented.
std::string AnchorRegisterCommand(const fs::path& data, const fs::path& dir) {
  return StrCat(Quote(test::CommandPath("anchor_register")), " --database_path ",
                Quote(data / "database.db"), " --reference_path ", Quote(data / "reference"),
                " --anchor_list_path ", Quote(dir / "anchors.txt"), " --place_image_list_path ",
                Quote(dir / "place_images.txt"), " --output_path ", Quote(dir / "augmented"));
}

// sequential_register of dir/frames.txt from dir/augmented into dir/name
// with `options`; its output.
test::CommandResult RegisterStress(const fs::path& data, const fs::path& dir,
                                   const std::string& name, const std::string& options) {
  return test::RunCommand(StrCat(Quote(test::CommandPath("sequential_register")),
                                 " --database_path ", Quote(data / "database.db"), " --input_path ",
                                 Quote(dir / "augmented"), " --image_list_path ",
                                 Quote(dir / "frames.txt"), " --output_path ", Quote(dir / name),
                                 " ", options, " 2>&1"));
}

class RepeatedParts : public test::SharedInputsTest<RepeatedParts> {
 public:
  static constexpr const char* kDirName = "repeated_parts";

  static bool BuildInputs() {
    data_ = test::RenderedDataset("test_faint_dash", "");
    test::WriteLabelledAnchors(data_ / "anchor_labels.txt", 5, Dir());
    test::WriteQueryFrameList(data_, Dir() / "frames.txt");
    return Run(AnchorRegisterCommand(data_, Dir()));
  }

  static test::CommandResult Register(const std::string& name, const std::string& options) {
    return RegisterStress(data_, Dir(), name, options);
  }

  static std::vector<double> Errors(const std::string& name) {
    return test::PositionErrors(ReadReconstruction(Dir() / name),
                                ReadReconstruction(data_ / "ground_truth"), "query/");
  }

  static inline fs::path data_;
};

// What registration_log.csv and trajectory.txt of DIR/name say of each
// registered frame's place, checked against the truth: every registered
// frame has a state and a confidence in [0, 1]; a frame more than 5 mm off is
// never reported on a trusted track (it is "uncertain", confidence at most
// 0.5); the trajectory's "uncertain:" comments are there if and only if some
// frame is uncertain. Returns the number of uncertain frames.
size_t CheckPlaceReport(const fs::path& folder, const Reconstruction& truth) {
  const Reconstruction model = ReadReconstruction(folder);
  size_t num_uncertain = 0;
  for (const FrameRecord& frame : ReadRegistrationLog(folder / "registration_log.csv")) {
    if (!frame.registered) {
      EXPECT_EQ(frame.state, PlaceState::kNone) << frame.name;
      continue;
    }
    EXPECT_NE(frame.state, PlaceState::kNone) << frame.name;
    EXPECT_GE(frame.place_confidence, 0.0) << frame.name;
    EXPECT_LE(frame.place_confidence, 1.0) << frame.name;
    const Image* image = model.FindImageWithName(frame.name);
    const Image* true_image = truth.FindImageWithName(frame.name);
    if (image == nullptr || true_image == nullptr) {
      ADD_FAILURE() << frame.name << " is registered in the log, not in both models";
      continue;
    }
    const double error =
        (ProjectionCenter(image->cam_from_world) - ProjectionCenter(true_image->cam_from_world))
            .norm();
    if (frame.state == PlaceState::kUncertain) {
      ++num_uncertain;
      EXPECT_LE(frame.place_confidence, 0.5) << frame.name;
    }
    if (error > 5.0) {
      EXPECT_EQ(frame.state, PlaceState::kUncertain)
          << frame.name << " is " << error << " mm off, reported " << PlaceStateName(frame.state);
    }
  }
  std::ifstream trajectory(folder / "trajectory.txt");
  size_t num_stretch_lines = 0;
  for (std::string line; std::getline(trajectory, line);) {
    num_stretch_lines += StringStartsWith(line, "# uncertain: ") ? 1 : 0;
  }
  EXPECT_EQ(num_stretch_lines > 0, num_uncertain > 0) << folder;
  return num_uncertain;
}

size_t NumWrong(const std::vector<double>& errors) {
  return static_cast<size_t>(
      std::count_if(errors.begin(), errors.end(), [](double error) { return error > 5.0; }));
}

TEST_F(RepeatedParts, NoFrameIsLeftOnAWrongCopy) {
  const test::CommandResult before =
      Register("before", "--SequentialRegistration.revise_contradicted_tracks 0");
  ASSERT_EQ(before.exit_code, 0) << before.output;
  const std::vector<double> errors_before = Errors("before");

  // Seen: 44 of 80 registered (the 20 frames of the dash have no feature),
  // none off, median 0.23 mm, on the build where neither run went wrong.
  const test::CommandResult after = Register("after", "");
  ASSERT_EQ(after.exit_code, 0) << after.output;
  const std::vector<double> errors = Errors("after");
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(NumWrong(errors), 0u) << "worst " << errors.back() << " mm";
  EXPECT_GE(errors.size(), errors_before.size());
  EXPECT_GE(errors.size(), 40u) << "of 80";
  EXPECT_LT(test::Median(errors), 0.5) << "median error (mm)";
  // Where the trial is off and a copy was taken, those frames are uncertain.
  const Reconstruction truth = ReadReconstruction(data_ / "ground_truth");
  const size_t uncertain_before = CheckPlaceReport(Dir() / "before", truth);
  const size_t uncertain_after = CheckPlaceReport(Dir() / "after", truth);
  std::cout << "faint dash: before " << errors_before.size() << " registered, "
            << NumWrong(errors_before) << " wrong, " << uncertain_before << " uncertain; after "
            << errors.size() << " registered, " << NumWrong(errors) << " wrong, " << uncertain_after
            << " uncertain, median " << test::Median(errors) << " mm\n";
}

// video_register on the same frames (the PNG folder, its names without
// "query/"), which computes its retrieval in process: relocalisation after
// the dash then has candidates, as sequential_register's has the
// database's. Seen on three reference builds: 41, 44 and 44 of 80 with
// retrieval, none wrong; without it 27 and 30 (none wrong), and 46 with 2
// wrong. So the test asks: none wrong with it, and no fewer frames right.
TEST_F(RepeatedParts, VideoRegisterRelocalisesWithItsOwnRetrieval) {
  {
    std::ofstream anchors(Dir() / "folder_anchors.txt");
    for (const std::string& name : ReadLines(Dir() / "anchors.txt")) {
      anchors << name.substr(std::string("query/").size()) << '\n';
    }
  }
  const auto run = [&](const std::string& name, const std::string& options) {
    return test::RunCommand(StrCat(Quote(test::CommandPath("video_register")), " --reference_path ",
                                   Quote(data_ / "reference"), " --database_path ",
                                   Quote(data_ / "database.db"), " --place_image_list_path ",
                                   Quote(Dir() / "place_images.txt"), " --image_path ",
                                   Quote(data_ / "images" / "query"), " --anchor_list_path ",
                                   Quote(Dir() / "folder_anchors.txt"), " --output_path ",
                                   Quote(Dir() / name), " ", options, " 2>&1"));
  };
  const auto errors = [&](const std::string& name) {
    return test::PositionErrors(ReadReconstruction(Dir() / name),
                                ReadReconstruction(data_ / "ground_truth"), "0",
                                [](const std::string& frame) { return "query/" + frame; });
  };
  const test::CommandResult without = run("video_without", "--VideoRegistration.retrieval 0");
  ASSERT_EQ(without.exit_code, 0) << without.output;
  const test::CommandResult with = run("video_with", "");
  ASSERT_EQ(with.exit_code, 0) << with.output;
  const std::vector<double> errors_without = errors("video_without");
  const std::vector<double> errors_with = errors("video_with");
  EXPECT_EQ(NumWrong(errors_with), 0u) << "worst " << errors_with.back() << " mm";
  const size_t right_with = errors_with.size() - NumWrong(errors_with);
  const size_t right_without = errors_without.size() - NumWrong(errors_without);
  EXPECT_GE(right_with, right_without);
  EXPECT_GE(right_with, 38u) << "of 80";
  std::cout << "video_register on the faint dash: " << errors_with.size()
            << " registered with retrieval (" << NumWrong(errors_with) << " wrong), "
            << errors_without.size() << " without (" << NumWrong(errors_without) << " wrong)\n";
}

// Bridging's stress, end to end: synthesize_inspection --preset
// test_blurred_dash (test_dash at twice the speed with a 0.04 s shutter: a
// look round on the spot, then a dash, whose frames keep a few features,
// matched with each other and hardly with the reference), its colmap
// reference, the first labelled query frame as the anchor, sequential_register
// with bridging (the default: pieces beside a side and in a gap, turns on the
// spot) and without (neither kind of piece).
// Seen on six local reference builds whose mapper kept 100 to 160 of the 160
// reference images: 39 to 48 of 80 without, 68 to 80 with, none wrong (68 where
// a pass was missing). Since build_reference.sh joins the mapper's models, six
// more builds held all 160 and gave 79 or 80. Before pieces had to start
// beside a registered frame that the motion reaches, CI's build put one on the
// copy (12 frames); before far retries needed a relocalisation's inliers, one
// build of the six had 8 retried frames on the copy, reported on the anchor's
// track. So the test asks: none wrong with bridging, no fewer right frames
// than without, 95% right on a whole reference, every frame off reported
// uncertain, a piece's frames uncertain and a turn's on its side's trusted
// track.
class BlurredDash : public test::SharedInputsTest<BlurredDash> {
 public:
  static constexpr const char* kDirName = "blurred_dash";

  static bool BuildInputs() {
    data_ = test::RenderedDataset("test_blurred_dash", "");
    test::WriteLabelledAnchors(data_ / "anchor_labels.txt", 1, Dir());
    test::WriteQueryFrameList(data_, Dir() / "frames.txt");
    return Run(AnchorRegisterCommand(data_, Dir()));
  }

  static inline fs::path data_;
};

TEST_F(BlurredDash, BridgesTheWeakStretchWithNoFrameOnACopy) {
  const test::CommandResult without =
      RegisterStress(data_, Dir(), "without",
                     "--SequentialRegistration.bridge_gaps 0 "
                     "--SequentialRegistration.relocalize_pieces 0");
  ASSERT_EQ(without.exit_code, 0) << without.output;
  const test::CommandResult with = RegisterStress(data_, Dir(), "with", "");
  ASSERT_EQ(with.exit_code, 0) << with.output;
  const Reconstruction truth = ReadReconstruction(data_ / "ground_truth");
  const auto errors = [&](const std::string& name) {
    return test::PositionErrors(ReadReconstruction(Dir() / name), truth, "query/");
  };
  const std::vector<double> errors_without = errors("without");
  const std::vector<double> errors_with = errors("with");
  ASSERT_FALSE(errors_with.empty());
  EXPECT_EQ(NumWrong(errors_with), 0u) << "worst " << errors_with.back() << " mm";
  const size_t right_with = errors_with.size() - NumWrong(errors_with);
  EXPECT_GE(right_with, errors_without.size() - NumWrong(errors_without));
  // The 95% of the 80 frames, where colmap's reference holds the
  // place: 152 or more of its 160 images (seen on six builds since the
  // mapper's models are joined; a reference without one of the passes loses
  // the dash, and is reported instead).
  const size_t num_reference_images = ReadReconstruction(data_ / "reference").NumImages();
  if (num_reference_images >= 152) {
    EXPECT_GE(right_with, 76u) << "of 80; the reference has " << num_reference_images;
  } else {
    std::cout << "blurred dash: the reference holds " << num_reference_images
              << " of 160 images; the 95% is not asked of it\n";
  }
  // A bridged frame is a piece's, on a track of its own that no anchor
  // confirmed (uncertain), or a turn's on the spot, on its side's track
  // (bridged where that is trusted).
  size_t num_pieces = 0, num_turns = 0;
  for (const FrameRecord& frame : ReadRegistrationLog(Dir() / "with" / "registration_log.csv")) {
    if (frame.method != RegistrationMethod::kBridged) continue;
    if (frame.state == PlaceState::kUncertain) {
      ++num_pieces;
      EXPECT_LE(frame.place_confidence, 0.5) << frame.name;
    } else {
      ++num_turns;
      EXPECT_EQ(frame.state, PlaceState::kBridged) << frame.name;
      EXPECT_EQ(frame.confidence, TrackConfidence::kTrusted) << frame.name;
    }
  }
  // A frame more than 5 mm off is uncertain, in both runs.
  CheckPlaceReport(Dir() / "without", truth);
  CheckPlaceReport(Dir() / "with", truth);
  std::cout << "blurred dash: without bridging " << errors_without.size() << " registered ("
            << NumWrong(errors_without) << " wrong), with " << errors_with.size() << " ("
            << NumWrong(errors_with) << " wrong; bridged: " << num_pieces << " in pieces, "
            << num_turns << " turning on the spot)\n";
}

}  // namespace
}  // namespace anchorloc
