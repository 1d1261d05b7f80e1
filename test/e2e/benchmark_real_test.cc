// scripts/benchmark_real.sh on a sequence made here from the test preset's
// first 30 query frames, their true poses as its ground_truth.txt: with stock
// colmap's features, matches and point_triangulator reference, every method
// registers every query frame; the every-phase runs of 1 frame in 2 and in 3
// give each query frame once, from the run of its phase; a sequence folder
// without its camera is reported as failed and the run exits non-zero; the
// data folder is only read. Run again with --reference_model mapper and
// --reuse 1, the same features and matches give a reference that colmap's
// mapper built and model_aligner placed by the true centres of its images,
// and ours and single_image_register register every query frame against it.
// The reference keeps camera.txt's camera, which refined focal lengths fit
// hardly better; with --reference_intrinsics refined they are taken; an
// unknown reference model or intrinsics mode is refused.
// scripts/refine_reference_intrinsics.sh, which makes that choice, gives back
// the rendered focal lengths of a reference whose camera is 3% off.
// scripts/benchmark_real_repeats.sh gives the spread of two runs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "eval/trajectory.h"
#include "eval/trajectory_evaluation.h"
#include "eval/trajectory_io.h"
#include "geometry/rigid3.h"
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

constexpr size_t kNumImages = 30;  // 10 reference images (1 in 3), 20 query frames

// Hash of every file under `folder` with its relative path, sorted.
std::vector<std::pair<std::string, uint64_t>> HashTree(const fs::path& folder) {
  std::vector<std::pair<std::string, uint64_t>> hashes;
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    if (entry.is_regular_file()) {
      hashes.emplace_back(fs::relative(entry.path(), folder).string(),
                          test::HashFile(entry.path()));
    }
  }
  std::sort(hashes.begin(), hashes.end());
  return hashes;
}

// The chamber sequence in `sequence`: the test preset's query/000000.png ...
// as 000000.png ..., its camera.txt and ground_truth.txt. Returns the truth
// and the rendered camera.
std::pair<Trajectory, Camera> WriteChamberSequence(const fs::path& sequence) {
  const fs::path dataset = test::TestPresetDataset();
  fs::create_directories(sequence / "images");
  const Reconstruction truth_model = ReadReconstruction(dataset / "ground_truth");
  const Trajectory truth_all = TrajectoryFromReconstruction(truth_model);
  Trajectory truth;
  for (size_t i = 0; i < kNumImages; ++i) {
    const std::string name = StrCat(std::string(i < 10 ? "00000" : "0000"), i, ".png");
    const Rigid3d* cam_from_world = truth_all.Find("query/" + name);
    if (cam_from_world == nullptr) ThrowError(dataset, ": no query/", name);
    truth.Add(name, *cam_from_world);
    fs::copy_file(dataset / "images" / "query" / name, sequence / "images" / name);
  }
  WriteTumTrajectory(truth, sequence / "ground_truth.txt");
  const Image* first = truth_model.FindImageWithName("query/000000.png");
  if (first == nullptr) ThrowError(dataset, ": no query/000000.png");
  const Camera camera = truth_model.GetCamera(first->camera_id);
  std::ofstream camera_file(sequence / "camera.txt");
  camera_file.precision(17);
  camera_file << CameraModelName(camera.model_id) << ' ' << camera.width << ' ' << camera.height;
  for (const double param : camera.params) camera_file << ' ' << param;
  camera_file << '\n';
  return {truth, camera};
}

fs::path BuildDir() { return test::CommandPath("sequential_register").parent_path().parent_path(); }

TEST(BenchmarkReal, RunsEveryMethodAndEveryPhaseOnASequenceWithTruth) {
  test::TempDir dir("benchmark_real_e2e");
  const fs::path data = dir / "data";
  const fs::path sequence = data / "chamber";
  const std::pair<Trajectory, Camera> chamber = WriteChamberSequence(sequence);
  const Trajectory& truth = chamber.first;
  const Camera& camera = chamber.second;
  // A second sequence without its camera.
  fs::create_directories(data / "no_camera" / "images");
  fs::copy_file(sequence / "ground_truth.txt", data / "no_camera" / "ground_truth.txt");
  const auto data_before = HashTree(data);

  const fs::path output = dir / "out";
  const fs::path build_dir = BuildDir();
  // The script on `data` into `out` with `options`; and the report it wrote.
  const auto benchmark = [&](const fs::path& out, const std::string& options) {
    return test::RunCommand(StrCat(
        "bash ", Quote(test::SourceRoot() / "scripts" / "benchmark_real.sh"), " ", Quote(data),
        " --output_path ", Quote(out), " --build_dir ", Quote(build_dir), " ", options, " 2>&1"));
  };
  const auto read_report = [&] {
    std::ifstream file(output / "benchmark_real.md");
    return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  };
  const test::CommandResult result =
      benchmark(output, "--sequences chamber,no_camera --max_num_features 1024");
  EXPECT_EQ(result.exit_code, 1) << result.output;  // no_camera fails, chamber runs
  EXPECT_EQ(HashTree(data), data_before);

  const std::string report = read_report();
  EXPECT_NE(report.find(StrCat("## no_camera: failed: ",
                               (data / "no_camera" / "camera.txt").string(), " is missing")),
            std::string::npos)
      << report;
  ASSERT_NE(report.find("## chamber"), std::string::npos) << result.output;
  for (const char* section :
       {"10 reference images (1 in 3, true poses, point_triangulator), 20 query frames",
        "| colmap mapper, fixed reference", "One query frame in 2 (10 frames)",
        "One query frame in 3 (7 frames)",
        "One query frame in 2, each of the 2 phases (20 frames, each from the run of its phase)",
        "One query frame in 3, each of the 3 phases (20 frames, each from the run of its phase)",
        "| Against | Frames Ours is closer on | Error ratio (geometric mean) | 95% interval |",
        "| Against | Frames Ours, 1 frame in 3, every phase is closer on |"}) {
    EXPECT_NE(report.find(section), std::string::npos) << section << "\n" << report;
  }

  // Ours on all query frames and on every phase: each query frame once, all
  // registered. Every estimate's median error is 0.03 to 0.04 mm on this
  // reference at the true poses (seen); the bound is 0.2 mm.
  const fs::path work = output / "chamber";
  std::vector<std::string> query = ReadLines(work / "query_images.txt");
  ASSERT_EQ(query.size(), 20u);
  // single_image_register's model holds the reference images too.
  for (const fs::path& estimate : {work / "ours" / "trajectory.txt", work / "ours_phases_2.txt",
                                   work / "ours_phases_3.txt", work / "single_image"}) {
    SCOPED_TRACE(estimate.string());
    const Trajectory trajectory = ReadTrajectory(estimate);
    std::vector<std::string> frames = trajectory.Names();
    if (estimate.filename() == "single_image") {
      frames.erase(std::remove_if(frames.begin(), frames.end(),
                                  [&](const std::string& name) {
                                    return std::find(query.begin(), query.end(), name) ==
                                           query.end();
                                  }),
                   frames.end());
    }
    std::sort(frames.begin(), frames.end());
    EXPECT_EQ(frames, query);
    std::vector<double> errors;
    for (const std::string& name : frames) {
      errors.push_back(
          (ProjectionCenter(*trajectory.Find(name)) - ProjectionCenter(*truth.Find(name))).norm());
    }
    EXPECT_LT(Median(errors), 0.2);
  }
  // The rendered camera is the true one: refined focal lengths fit the
  // reference little better than its points alone adjusted, so it stays.
  const auto expect_reference_camera = [&](double focal_tolerance) {
    const Reconstruction reference = ReadReconstruction(work / "reference");
    ASSERT_EQ(reference.NumCameras(), 1u);
    const Camera& used = reference.GetCamera(reference.CameraIds()[0]);
    ASSERT_EQ(used.model_id, camera.model_id);
    ASSERT_EQ(used.params.size(), camera.params.size());
    const std::vector<size_t> focal = camera.FocalLengthIdxs();
    for (size_t i = 0; i < camera.params.size(); ++i) {
      const bool is_focal = std::find(focal.begin(), focal.end(), i) != focal.end();
      EXPECT_NEAR(used.params[i], camera.params[i],
                  (is_focal ? focal_tolerance : 1e-9) * std::max(1.0, std::abs(camera.params[i])))
          << i;
    }
  };
  expect_reference_camera(1e-9);
  {
    const std::vector<std::string> choice = ReadLines(work / "reference_intrinsics.txt");
    ASSERT_EQ(choice.size(), 1u);
    EXPECT_EQ(choice[0].find("as given: refined focal lengths give "), 0u) << choice[0];
  }
  // scripts/refine_reference_intrinsics.sh by itself. On the reference with
  // its focal lengths 3% too long, refining them lowers the RMS error far
  // more than a tenth (auto takes them), and gives back the rendered ones
  // (to 0.1%); on the reference as it is, the model is kept bit
  // for bit. The inputs are only read; a bad mode or an existing output
  // exits 2.
  {
    const fs::path script = test::SourceRoot() / "scripts" / "refine_reference_intrinsics.sh";
    const auto refine = [&](const fs::path& input, const fs::path& out, const std::string& extra) {
      return test::RunCommand(StrCat("bash ", Quote(script), " --input_path ", Quote(input),
                                     " --output_path ", Quote(out), " ", extra, " 2>&1"));
    };
    Reconstruction off = ReadReconstruction(work / "reference");
    for (const size_t i : camera.FocalLengthIdxs()) {
      off.GetCamera(off.CameraIds()[0]).params[i] *= 1.03;
    }
    fs::create_directories(dir / "focal_off");
    WriteReconstructionBinary(off, dir / "focal_off");
    const auto off_before = HashTree(dir / "focal_off");
    const test::CommandResult refined = refine(dir / "focal_off", dir / "refined_off", "");
    ASSERT_EQ(refined.exit_code, 0) << refined.output;
    EXPECT_NE(refined.output.find("focal lengths refined: RMS reprojection error "),
              std::string::npos)
        << refined.output;
    EXPECT_EQ(HashTree(dir / "focal_off"), off_before);
    const Reconstruction back = ReadReconstruction(dir / "refined_off");
    for (const size_t i : camera.FocalLengthIdxs()) {
      EXPECT_NEAR(back.GetCamera(back.CameraIds()[0]).params[i], camera.params[i],
                  1e-3 * camera.params[i])
          << i;
    }
    const test::CommandResult kept =
        refine(work / "reference", dir / "kept", "--report_path " + Quote(dir / "kept.txt"));
    ASSERT_EQ(kept.exit_code, 0) << kept.output;
    const std::vector<std::string> kept_line = ReadLines(dir / "kept.txt");
    ASSERT_EQ(kept_line.size(), 1u);
    EXPECT_EQ(kept_line[0].find("as given: refined focal lengths give "), 0u) << kept_line[0];
    EXPECT_EQ(HashTree(dir / "kept"), HashTree(work / "reference"));
    EXPECT_EQ(refine(work / "reference", dir / "bad", "--mode fixed").exit_code, 2);
    EXPECT_FALSE(fs::exists(dir / "bad"));
    EXPECT_EQ(refine(work / "reference", dir / "kept", "").exit_code, 2);  // exists
  }

  // Each phase's run leads with the anchor and holds its own frames.
  const std::vector<std::string> phase = ReadLines(work / "query_every_3_from_2.txt");
  ASSERT_EQ(phase.size(), 7u);  // the anchor and query frames 2, 5, ..., 17
  EXPECT_EQ(phase[0], query[0]);
  EXPECT_EQ(phase[1], query[2]);
  EXPECT_EQ(phase[6], query[17]);

  // The reference of colmap's mapper, on the features and matches of the
  // run above.
  const test::CommandResult mapper =
      benchmark(output, "--sequences chamber --reuse 1 --reference_model mapper");
  ASSERT_EQ(mapper.exit_code, 0) << mapper.output;
  EXPECT_NE(mapper.output.find("chamber: reusing the features and matches"), std::string::npos)
      << mapper.output;
  EXPECT_EQ(HashTree(data), data_before);
  const std::string mapper_report = read_report();
  EXPECT_NE(mapper_report.find("10 reference images (1 in 3, colmap mapper, aligned to the true "
                               "centres, focal lengths refined), 20 query frames"),
            std::string::npos)
      << mapper_report;
  // The reference is what colmap's mapper made of the reference images. It
  // is not deterministic, and it is not the truth here: on this probe's
  // nearly straight path a similarity from the camera centres leaves the roll
  // about the path free, and the mapper folds some images onto the next
  // swirler (median centre errors 0.1 to 16 mm, rotations 4 to 80 degrees,
  // seen). So the errors are not bounded; the note and the model must agree.
  const std::vector<std::string> reference_note = ReadLines(work / "reference_model.txt");
  ASSERT_EQ(reference_note.size(), 2u);
  size_t num_aligned = 0;
  double max_alignment_error = 0.0;
  ASSERT_EQ(std::sscanf(reference_note[0].c_str(),
                        "%zu images in colmap mapper's largest model; alignment inliers within %lf",
                        &num_aligned, &max_alignment_error),
            2)
      << reference_note[0];
  EXPECT_GT(max_alignment_error, 0.0);
  const Reconstruction mapper_reference = ReadReconstruction(work / "reference");
  EXPECT_EQ(mapper_reference.NumImages(), num_aligned);
  EXPECT_GE(num_aligned, 3u);
  // The second line counts the images beyond that bound of their true
  // centres, as the model and the truth give them, and the report shows it.
  size_t num_beyond = 0;
  for (const image_t image_id : mapper_reference.ImageIds()) {
    const Image& image = mapper_reference.GetImage(image_id);
    const Rigid3d* true_cam_from_world = truth.Find(image.name);
    ASSERT_NE(true_cam_from_world, nullptr) << image.name;
    const double distance =
        (ProjectionCenter(image.cam_from_world) - ProjectionCenter(*true_cam_from_world)).norm();
    num_beyond += distance > max_alignment_error ? 1 : 0;
  }
  const std::string beyond_note =
      StrCat(num_beyond, " of the ", num_aligned, " aligned reference images lie beyond ");
  EXPECT_EQ(reference_note[1].rfind(beyond_note, 0), 0u) << reference_note[1];
  EXPECT_NE(mapper_report.find("Reference: " + reference_note[1] + "."), std::string::npos)
      << mapper_report;
  // Every query frame registered by ours (all, every phase of 1 in 3) and by
  // single_image_register.
  for (const fs::path& estimate :
       {work / "ours" / "trajectory.txt", work / "ours_phases_3.txt", work / "single_image"}) {
    SCOPED_TRACE(estimate.string());
    std::vector<std::string> frames = ReadTrajectory(estimate).Names();
    std::vector<std::string> registered_query;
    for (const std::string& name : query) {
      if (std::find(frames.begin(), frames.end(), name) != frames.end()) {
        registered_query.push_back(name);
      }
    }
    EXPECT_EQ(registered_query, query);
  }

  // Refined focal lengths whatever they gain: within 0.1% of the rendered
  // camera's (0.01% seen), the rest as given.
  const test::CommandResult refined =
      benchmark(output, "--sequences chamber --reuse 1 --reference_intrinsics refined");
  ASSERT_EQ(refined.exit_code, 0) << refined.output;
  const std::string refined_report = read_report();
  EXPECT_NE(refined_report.find("10 reference images (1 in 3, true poses, point_triangulator, "
                                "focal lengths refined), 20 query frames"),
            std::string::npos)
      << refined_report;
  expect_reference_camera(1e-3);

  const test::CommandResult bad_intrinsics =
      benchmark(dir / "unknown", "--reference_intrinsics fixed");
  EXPECT_EQ(bad_intrinsics.exit_code, 2) << bad_intrinsics.output;
  EXPECT_NE(
      bad_intrinsics.output.find("--reference_intrinsics 'fixed' is not auto, refined or given"),
      std::string::npos)
      << bad_intrinsics.output;
  const test::CommandResult unknown = benchmark(dir / "unknown", "--reference_model sfm");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("--reference_model 'sfm' is neither true_poses nor mapper"),
            std::string::npos)
      << unknown.output;
}

// scripts/benchmark_real_repeats.sh: two runs of the benchmark from scratch,
// each with its own database, and their spread: a row per sampling, ours'
// medians within the bound above, every frame registered in both runs. Run
// again, the completed runs are kept; other options on the same output, and
// --reuse, are refused.
TEST(BenchmarkReal, RepeatsReportEachCellsSpreadOverRunsFromScratch) {
  test::TempDir dir("benchmark_real_repeats");
  const fs::path data = dir / "data";
  WriteChamberSequence(data / "chamber");
  const fs::path output = dir / "out";
  const auto repeats = [&](const std::string& options) {
    return test::RunCommand(
        StrCat("bash ", Quote(test::SourceRoot() / "scripts" / "benchmark_real_repeats.sh"), " ",
               Quote(data), " --output_path ", Quote(output), " --build_dir ", Quote(BuildDir()),
               " ", options, " 2>&1"));
  };
  const std::string options = "--repeats 2 --sequences chamber --max_num_features 1024";
  const test::CommandResult result = repeats(options);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* run : {"run_1", "run_2"}) {
    EXPECT_TRUE(fs::exists(output / run / "complete")) << run;
    EXPECT_TRUE(fs::exists(output / run / "chamber" / "database.db")) << run;
  }
  const std::vector<std::string> lines = ReadLines(output / "repeats.md");
  std::vector<std::string> rows;
  for (const std::string& line : lines) {
    if (line.rfind("| chamber |", 0) == 0) rows.push_back(line);
  }
  ASSERT_EQ(rows.size(), 3u) << result.output;
  const std::vector<std::string> samplings = {"all", "1 in 2, every phase", "1 in 3, every phase"};
  for (size_t r = 0; r < rows.size(); ++r) {
    SCOPED_TRACE(rows[r]);
    // | chamber | sampling | frames | least / median / greatest | best ... |
    // at most | closer | as many |
    std::vector<std::string> cells;
    std::stringstream row(rows[r]);
    for (std::string cell; std::getline(row, cell, '|');) cells.push_back(StringTrim(cell));
    ASSERT_EQ(cells.size(), 10u);
    EXPECT_EQ(cells[2].rfind(samplings[r], 0), 0u);
    EXPECT_EQ(cells[3].rfind("20", 0), 0u);
    double least = 0, median = 0, greatest = 0;
    ASSERT_EQ(std::sscanf(cells[4].c_str(), "%lf / %lf / %lf", &least, &median, &greatest), 3);
    // Two runs: the median is their mean (to the table's 0.01 mm).
    EXPECT_LE(least, greatest);
    EXPECT_NEAR(median, 0.5 * (least + greatest), 0.0051);
    EXPECT_GT(least, 0.0);
    EXPECT_LT(greatest, 0.2);  // the bound of the test above
    EXPECT_NE(cells[5].find("(single_image_register: "), std::string::npos);
    // Each run compares its 20 query frames with the best baseline's.
    int closer = -1, compared = -1;
    ASSERT_EQ(std::sscanf(cells[7].c_str(), "%d of %d", &closer, &compared), 2);
    EXPECT_EQ(compared, 40);
    EXPECT_GE(closer, 0);
    EXPECT_LE(closer, compared);
    EXPECT_EQ(cells[8], "2 of 2");
    // The chance of the cell, from each run's paired comparison: shares.
    double least_chance = -1, median_chance = -1, greatest_chance = -1;
    ASSERT_EQ(std::sscanf(cells[9].c_str(), "%lf%% / %lf%% / %lf%%", &least_chance, &median_chance,
                          &greatest_chance),
              3)
        << cells[9];
    // The least and the greatest of the two runs' reports (one decimal).
    const char* folders[] = {"report", "report_phases_2", "report_phases_3"};
    std::vector<double> run_chances;
    for (const char* run : {"run_1", "run_2"}) {
      for (const std::string& line :
           ReadLines(output / run / "chamber" / folders[r] / "report.md")) {
        if (line.rfind("| every other estimate |", 0) != 0) continue;
        // "| every other estimate | | | | 12.5% |": the fifth cell.
        const std::vector<std::string> parts = StringSplit(line, "|");
        ASSERT_GE(parts.size(), 6u) << line;
        run_chances.push_back(std::stod(StringTrim(parts[5])));
      }
    }
    ASSERT_EQ(run_chances.size(), 2u);
    EXPECT_NEAR(least_chance, std::min(run_chances[0], run_chances[1]), 0.051);
    EXPECT_NEAR(greatest_chance, std::max(run_chances[0], run_chances[1]), 0.051);
    EXPECT_NEAR(median_chance, 0.5 * (run_chances[0] + run_chances[1]), 0.051);
    EXPECT_GE(least_chance, 0.0);
    EXPECT_LE(greatest_chance, 100.0);
  }
  EXPECT_NE(result.output.find("| chamber | all |"), std::string::npos);

  const test::CommandResult again = repeats(options);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("run 2 of 2 completed before; kept"), std::string::npos)
      << again.output;
  EXPECT_EQ(ReadLines(output / "repeats.md"), lines);
  const test::CommandResult other = repeats("--repeats 2 --sequences chamber");
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.output.find("holds runs made with other options"), std::string::npos)
      << other.output;
  EXPECT_EQ(repeats(options + " --reuse 1").exit_code, 2);
}

}  // namespace
}  // namespace anchorloc
