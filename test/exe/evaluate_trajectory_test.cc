// Command-level tests of evaluate_trajectory on files written by our own
// writers (COLMAP binary/text models, TUM trajectories) in a temporary folder.
#include "exe/evaluate_trajectory.h"

#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "eval/eval_test_util.h"
#include "eval/trajectory_io.h"
#include "scene/reconstruction_io.h"
#include "support/test_support.h"
#include "util/file.h"
#include "util/string.h"

// Fontconfig (under cairo's text) keeps its configuration cache until exit
// by design; LeakSanitizer (ANCHORLOC_SANITIZE builds) would report it.
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so"; }

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

int Run(std::vector<std::string> args) {
  args.insert(args.begin(), "evaluate_trajectory");
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  return RunEvaluateTrajectory(static_cast<int>(argv.size()), argv.data());
}

// Runs the command and returns its stdout.
std::string RunCapturingStdout(const std::vector<std::string>& args, int* exit_code) {
  testing::internal::CaptureStdout();
  *exit_code = Run(args);
  return testing::internal::GetCapturedStdout();
}

// A truth model holding 60 query frames and 10 reference images (all passes),
// the reference model, and two estimates:
//   text model "ours": query frames 0..53 exact but frame 5 off by 12 mm,
//                      plus the reference images (as anchor_register keeps them);
//   TUM "sfm":         query frames 20..59 in a scaled world (on-the-fly SfM).
struct Scene {
  test::TempDir dir{"evaluate"};
  Trajectory truth_query = test::MakeHelixTrajectory(60);
  Scene() {
    Trajectory truth = truth_query;
    Trajectory reference;
    for (size_t i = 0; i < 10; ++i) {
      const Rigid3d pose(test::RandomRotation(&rng), Eigen::Vector3d(i, 0, 0));
      truth.Add("db_" + test::FrameName(i), pose);
      reference.Add("db_" + test::FrameName(i), pose);
    }
    Trajectory ours = reference;
    for (size_t i = 0; i < 54; ++i) {
      Rigid3d world_from_cam = truth_query.Find(test::FrameName(i))->Inverse();
      if (i == 5) world_from_cam.translation.z() += 12;
      ours.Add(test::FrameName(i), world_from_cam.Inverse());
    }
    Trajectory sfm_in_truth;
    for (size_t i = 20; i < 60; ++i) {
      sfm_in_truth.Add(test::FrameName(i), *truth_query.Find(test::FrameName(i)));
    }
    const Trajectory sfm = test::TransformTrajectory(
        sfm_in_truth, 0.01, Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitX())),
        Eigen::Vector3d(0.3, 0.1, -2));
    for (const char* folder : {"truth", "reference", "ours"}) fs::create_directories(dir / folder);
    WriteReconstructionBinary(test::MakeReconstruction(truth), dir / "truth");
    WriteReconstructionBinary(test::MakeReconstruction(reference), dir / "reference");
    WriteReconstructionText(test::MakeReconstruction(ours, 40, 2), dir / "ours");
    WriteTumTrajectory(sfm, dir / "sfm.txt");
  }
  std::mt19937 rng{21};
};

TEST(EvaluateTrajectory, PrintsTheTableAndWritesTheReport) {
  Scene scene;
  const fs::path report = scene.dir / "report";
  int exit_code = -1;
  const std::string table = RunCapturingStdout(
      {"--ground_truth_path", (scene.dir / "truth").string(), "--reference_path",
       (scene.dir / "reference").string(), "--estimate_path", (scene.dir / "ours").string(),
       "--estimate_path", (scene.dir / "sfm.txt").string(), "--label", "Ours", "--label",
       "On-the-fly SfM", "--alignment", "sim3", "--output_path", report.string()},
      &exit_code);
  ASSERT_EQ(exit_code, 0);
  const std::vector<std::string> lines = StringSplit(StringTrim(table), "\n");
  ASSERT_EQ(lines.size(), 4u) << table;
  // Ours: 54 of the 60 query frames (reference images excluded), one wrong.
  const std::vector<std::string> ours = StringSplit(lines[2], "|");
  EXPECT_EQ(StringTrim(ours[1]), "Ours");
  EXPECT_EQ(StringTrim(ours[2]), "54 (90.0%)");
  EXPECT_EQ(StringTrim(ours[3]), "0.22");  // 12 mm / 54
  EXPECT_EQ(StringTrim(ours[4]), "0.00");
  EXPECT_EQ(StringTrim(ours[9]), "1");
  // On-the-fly SfM: 40 frames, sim3 recovers the scale 100 exactly.
  const std::vector<std::string> sfm = StringSplit(lines[3], "|");
  EXPECT_EQ(StringTrim(sfm[2]), "40 (66.7%)");
  EXPECT_EQ(StringTrim(sfm[3]), "0.00");
  EXPECT_EQ(StringTrim(sfm[8]), "66.7%");
  EXPECT_EQ(StringTrim(sfm[9]), "0");

  for (const char* file : {"metrics.json", "errors.csv", "report.md", "trajectory_top.png",
                           "error_by_frame.png", "cumulative_error.png"}) {
    EXPECT_TRUE(fs::is_regular_file(report / file)) << file;
  }
  const std::string json = ReadFileContents(report / "metrics.json");
  EXPECT_NE(json.find("\"num_excluded_reference_frames\": 10"), std::string::npos);
  EXPECT_NE(json.find("\"num_frames\": 60"), std::string::npos);
  EXPECT_EQ(ReadLines(report / "errors.csv").size(), 1u + 2 * 60);
  EXPECT_NE(ReadFileContents(report / "report.md").find(table), std::string::npos);
  // Nothing else beside the report: the temporary folder was renamed.
  size_t num_entries = 0;
  for (const auto& entry : fs::directory_iterator(scene.dir.path())) {
    (void)entry;
    ++num_entries;
  }
  EXPECT_EQ(num_entries, 5u);  // truth, reference, ours, sfm.txt, report
}

TEST(EvaluateTrajectory, ImageListSelectsFramesAndDefaultLabelsAreNames) {
  Scene scene;
  std::ofstream(scene.dir / "frames.txt") << "# query frames\n"
                                          << test::FrameName(0) << "\n\n"
                                          << test::FrameName(5) << "\n"
                                          << test::FrameName(58) << "\n";
  int exit_code = -1;
  const std::string table =
      RunCapturingStdout({"--ground_truth_path", (scene.dir / "truth").string(), "--estimate_path",
                          (scene.dir / "ours").string(), "--image_list_path",
                          (scene.dir / "frames.txt").string(), "--Evaluation.thresholds", "0.5,20"},
                         &exit_code);
  ASSERT_EQ(exit_code, 0);
  EXPECT_NE(table.find("| ours "), std::string::npos) << table;
  EXPECT_NE(table.find("2 (66.7%)"), std::string::npos) << table;
  EXPECT_NE(table.find("Wrong (> 20 mm)"), std::string::npos) << table;
  EXPECT_NE(table.find("<= 0.5 mm"), std::string::npos) << table;
}

// An estimate whose images sit in a folder the truth's names lack pairs with
// --name_match basename only.
TEST(EvaluateTrajectory, BaseNamesPairFramesAcrossFolders) {
  Scene scene;
  Trajectory in_folder;
  for (size_t i = 0; i < 6; ++i) {
    in_folder.Add("query/" + test::FrameName(i), *scene.truth_query.Find(test::FrameName(i)));
  }
  WriteTumTrajectory(in_folder, scene.dir / "in_folder.txt");
  const std::vector<std::string> args = {
      "--ground_truth_path", (scene.dir / "truth").string(),
      "--reference_path",    (scene.dir / "reference").string(),
      "--estimate_path",     (scene.dir / "in_folder.txt").string()};
  int exit_code = -1;
  EXPECT_NE(RunCapturingStdout(args, &exit_code).find(" 0 (0.0%) |"), std::string::npos);
  std::vector<std::string> by_base_name = args;
  by_base_name.insert(by_base_name.end(), {"--name_match", "basename"});
  const std::string table = RunCapturingStdout(by_base_name, &exit_code);
  ASSERT_EQ(exit_code, 0);
  EXPECT_NE(table.find(" 6 (10.0%) |"), std::string::npos) << table;
  by_base_name.back() = "folder";
  RunCapturingStdout(by_base_name, &exit_code);
  EXPECT_NE(exit_code, 0);
}

TEST(EvaluateTrajectory, RefusesAnExistingOutputUnlessOverwrite) {
  Scene scene;
  const fs::path report = scene.dir / "report";
  fs::create_directories(report);
  std::ofstream(report / "old.txt") << "old";
  const std::vector<std::string> args = {"--ground_truth_path", (scene.dir / "truth").string(),
                                         "--estimate_path",     (scene.dir / "sfm.txt").string(),
                                         "--alignment",         "sim3",
                                         "--output_path",       report.string()};
  int exit_code = -1;
  RunCapturingStdout(args, &exit_code);
  EXPECT_NE(exit_code, 0);
  EXPECT_TRUE(fs::exists(report / "old.txt"));
  std::vector<std::string> overwrite = args;
  overwrite.insert(overwrite.end(), {"--overwrite", "1"});
  RunCapturingStdout(overwrite, &exit_code);
  EXPECT_EQ(exit_code, 0);
  EXPECT_FALSE(fs::exists(report / "old.txt"));
  EXPECT_TRUE(fs::exists(report / "metrics.json"));
}

// The truth of an 8-image arc whose database the test writes
// (eval_test_util.h), frame 5 turned 3 degrees about its centre; the
// estimate is the arc's true poses.
TEST(EvaluateTrajectory, ChecksTheTruthAgainstTheDatabase) {
  test::TempDir dir("evaluate_truth_check");
  test::WriteArcDatabase(dir / "database.db", 8);
  const Trajectory estimate = test::ArcTrajectory(8);
  Trajectory truth;
  for (int i = 0; i < 8; ++i) {
    const Rigid3d pose = *estimate.Find(test::FrameName(i));
    truth.Add(test::FrameName(i),
              i == 5 ? test::TurnedAboutItsCentre(pose, 3.0, Eigen::Vector3d(1, 2, 0)) : pose);
  }
  WriteTumTrajectory(truth, dir / "truth.txt");
  WriteTumTrajectory(estimate, dir / "estimate.txt");
  const auto report_of = [&](const std::string& name, const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"--ground_truth_path", (dir / "truth.txt").string(),
                                     "--estimate_path",     (dir / "estimate.txt").string(),
                                     "--output_path",       (dir / name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    int exit_code = -1;
    RunCapturingStdout(args, &exit_code);
    EXPECT_EQ(exit_code, 0) << name;
    return ReadFileContents(dir / name / "report.md");
  };
  const uint64_t database_hash = test::HashFile(dir / "database.db");
  const std::string report =
      report_of("checked", {"--database_path", (dir / "database.db").string()});
  EXPECT_EQ(test::HashFile(dir / "database.db"), database_hash);  // read only
  const size_t section = report.find("## Ground truth against the matches");
  ASSERT_NE(section, std::string::npos) << report;
  EXPECT_NE(report.find("8 truth frames in 27 verified pairs", section), std::string::npos);
  EXPECT_NE(report.find("- 1 frame disagrees", section), std::string::npos);
  EXPECT_NE(report.find("| " + test::FrameName(5) + " | ", section), std::string::npos);
  EXPECT_EQ(report.find("| " + test::FrameName(4) + " | ", section), std::string::npos);
  const std::string json = ReadFileContents(dir / "checked" / "metrics.json");
  EXPECT_NE(json.find("\"disagreeing_frames\": [{\"name\": \"" + test::FrameName(5) + "\""),
            std::string::npos)
      << json;
  // The estimate (the poses the keypoints were made at) explains the images
  // better than the truth does: frame 5 at least, and the median over frames.
  std::smatch match;
  ASSERT_TRUE(std::regex_search(
      json, match,
      std::regex("\"match_check\": \\{\"num_frames\": 8, \"median_error_px\": ([0-9.e-]+), "
                 "\"truth_median_error_px\": ([0-9.e-]+), \"num_below_truth\": ([0-9]+)\\}")))
      << json;
  EXPECT_LT(std::stod(match[1]), std::stod(match[2]));
  EXPECT_GE(std::stoi(match[3]), 1);
  EXPECT_NE(report.find("| estimate | 8 | ", section), std::string::npos) << report;
  // match_check.csv: a row per frame; frame 5 explained better at the estimate.
  const std::vector<std::string> csv = ReadLines(dir / "checked" / "match_check.csv");
  ASSERT_EQ(csv.size(), 1u + 8);
  EXPECT_EQ(csv[0], "estimate,image_name,median_pair_error_px,truth_median_pair_error_px");
  const std::vector<std::string> frame_5 = StringSplit(csv[6], ",");
  ASSERT_EQ(frame_5.size(), 4u) << csv[6];
  EXPECT_EQ(frame_5[1], test::FrameName(5));
  EXPECT_LT(std::stod(frame_5[2]), std::stod(frame_5[3])) << csv[6];
  // A model folder's poses are checked with its own cameras. Frame 3 alone
  // evaluated: with the database's focal length (400 px) it agrees as in the
  // TUM estimate; a model giving it a camera of 300 px does not (its rays a
  // third wider than its partners').
  for (const double focal : {400.0, 300.0}) {
    Reconstruction model = test::MakeReconstruction(estimate);
    model.GetCamera(1).params = {400, 400, 320, 240};
    Camera frame_camera = model.GetCamera(1);
    frame_camera.camera_id = 2;
    frame_camera.params = {focal, focal, 320, 240};
    model.AddCamera(frame_camera);
    model.GetImage(4).camera_id = 2;  // frame 3 (ids from 1)
    const fs::path model_dir = dir / ("model_" + std::to_string(static_cast<int>(focal)));
    fs::create_directories(model_dir);
    WriteReconstructionBinary(model, model_dir);
  }
  std::ofstream(dir / "frame_3.txt") << test::FrameName(3) << "\n";
  const auto match_median = [](const std::string& metrics, const std::string& label) {
    std::smatch found;
    const std::regex pattern("\"label\": \"" + label +
                             "\"[^]*?\"match_check\": \\{\"num_frames\": 1, "
                             "\"median_error_px\": ([0-9.e-]+)");
    return std::regex_search(metrics, found, pattern) ? std::stod(found[1]) : -1.0;
  };
  report_of("models",
            {"--database_path", (dir / "database.db").string(), "--estimate_path",
             (dir / "model_400").string(), "--estimate_path", (dir / "model_300").string(),
             "--image_list_path", (dir / "frame_3.txt").string()});
  const std::string models_json = ReadFileContents(dir / "models" / "metrics.json");
  const double agreeing = match_median(models_json, "model_400");
  EXPECT_GT(agreeing, 0.0) << models_json;
  EXPECT_LT(agreeing, 0.4) << models_json;
  EXPECT_GT(match_median(models_json, "model_300"), 2.0) << models_json;
  // A TUM truth is checked with the --reference_path model's cameras (by the
  // database's camera id): one with its principal point 150 px off moves
  // every pair's rays off the true epipolar geometry (1.49 px against 0.2
  // with the database's camera).
  Trajectory reference_frames;
  for (const int i : {0, 7}) {
    reference_frames.Add(test::FrameName(i), *estimate.Find(test::FrameName(i)));
  }
  Reconstruction reference = test::MakeReconstruction(reference_frames);
  reference.GetCamera(1).params = {400, 400, 320, 90};
  fs::create_directories(dir / "reference");
  WriteReconstructionBinary(reference, dir / "reference");
  report_of("with_reference", {"--database_path", (dir / "database.db").string(),
                               "--reference_path", (dir / "reference").string()});
  const std::string reference_json = ReadFileContents(dir / "with_reference" / "metrics.json");
  const auto best_pair_median = [](const std::string& metrics) {
    std::smatch found;
    return std::regex_search(metrics, found,
                             std::regex("\"median_best_pair_error_px\": ([0-9.e-]+)"))
               ? std::stod(found[1])
               : -1.0;
  };
  EXPECT_GT(best_pair_median(reference_json), 1.0) << reference_json;
  EXPECT_GT(best_pair_median(json), 0.0);
  EXPECT_LT(best_pair_median(json), 0.4) << json;
  // A higher threshold lets it pass; without a database there is no check.
  const std::string lenient = report_of(
      "lenient",
      {"--database_path", (dir / "database.db").string(), "--TruthCheck.max_error_px", "1000"});
  EXPECT_NE(lenient.find("- 0 frames disagree"), std::string::npos);
  EXPECT_EQ(report_of("unchecked", {}).find("## Ground truth against"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "unchecked" / "match_check.csv"));
}

TEST(EvaluateTrajectory, BadArgumentsFail) {
  Scene scene;
  const std::vector<std::string> base = {"--ground_truth_path", (scene.dir / "truth").string(),
                                         "--estimate_path", (scene.dir / "ours").string()};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = base;
    args.insert(args.end(), extra.begin(), extra.end());
    int exit_code = -1;
    RunCapturingStdout(args, &exit_code);
    return exit_code;
  };
  EXPECT_EQ(with({}), 0);
  EXPECT_NE(with({"--alignment", "affine"}), 0);
  EXPECT_NE(with({"--Evaluation.thresholds", "1,x"}), 0);
  EXPECT_NE(with({"--Evaluation.thresholds", "5,1"}), 0);
  EXPECT_NE(with({"--label", "a", "--label", "b"}), 0);
  EXPECT_NE(with({"--Plot.top_view", "side"}), 0);
  EXPECT_NE(with({"--estimate_path", (scene.dir / "missing").string()}), 0);
  EXPECT_NE(with({"--database_path", (scene.dir / "missing.db").string()}), 0);
  EXPECT_NE(with({"--TruthCheck.max_error_px", "0"}), 0);
  int exit_code = -1;
  RunCapturingStdout({"-h"}, &exit_code);
  EXPECT_EQ(exit_code, 0);
  RunCapturingStdout({"--ground_truth_path", (scene.dir / "truth").string()}, &exit_code);
  EXPECT_NE(exit_code, 0);
}

}  // namespace
}  // namespace anchorloc
