// scripts/batch_localize.sh on three videos of the test preset's query pass
// against one REF_DIR (scripts/make_reference_dir.sh): two H.264 videos,
// one with its anchors detected by the CNN, one with an anchor list, and a
// truncated one. Locally (two at a time), resumed, and as a job array on a
// real single-node Slurm cluster (scripts/slurm_local.sh), which must give
// the local run's trajectories; the corrupt video is reported failed and
// stops neither; REF_DIR is only read.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "eval/trajectory_evaluation.h"
#include "eval/trajectory_io.h"
#include "geometry/rigid3.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

// The videos: the query frames they hold (first, count) in the test preset.
struct Video {
  const char* id;
  int first_frame;
  int num_frames;
};
constexpr Video kVideos[] = {{"entry", 0, 12}, {"later", 10, 12}};
// Options every video's localization takes: matching sized for CI (as
// build_reference.sh's on this preset), one thread a video, three detected
// anchors.
constexpr const char* kBatchOptions =
    " --num_threads 1 --SiftMatching.max_num_trials 200 --num_retrieved 10"
    " --AnchorDetector.num_anchors 3";

// One row of summary.csv by column name.
using SummaryRow = std::map<std::string, std::string>;

// summary.csv's rows by id. The path (2nd) and error (last) fields are
// quoted; the fields between them hold no comma.
std::map<std::string, SummaryRow> ReadSummary(const fs::path& path) {
  const std::vector<std::string> lines = ReadLines(path);
  if (lines.empty()) ThrowError(path.string(), ": empty");
  const std::vector<std::string> header = StringSplit(lines[0], ",");
  std::map<std::string, SummaryRow> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const size_t path_start = line.find(",\"");
    const size_t path_end = line.find("\",", path_start + 2);
    const size_t error_start = line.rfind(",\"");
    if (path_start == std::string::npos || path_end == std::string::npos ||
        error_start <= path_end) {
      ThrowError(path.string(), ":", i + 1, ": not a summary row: ", line);
    }
    std::vector<std::string> fields = {line.substr(0, path_start),
                                       line.substr(path_start + 2, path_end - path_start - 2)};
    for (const std::string& field :
         StringSplit(line.substr(path_end + 2, error_start - path_end - 2), ",")) {
      fields.push_back(field);
    }
    fields.push_back(line.substr(error_start + 2, line.size() - error_start - 3));
    if (fields.size() != header.size()) {
      ThrowError(path.string(), ":", i + 1, ": ", fields.size(), " fields for ", header.size(),
                 " columns");
    }
    SummaryRow row;
    for (size_t k = 0; k < header.size(); ++k) row[header[k]] = fields[k];
    rows[row["id"]] = row;
  }
  return rows;
}

// A video's trajectory with its frames named as the query frames they are
// (query/frame_00000K.png of a video from frame F is query/0000{F+K}.png).
Trajectory AsQueryFrames(const Trajectory& trajectory, int first_frame) {
  Trajectory renamed;
  for (const std::string& name : trajectory.Names()) {
    const int k = std::stoi(name.substr(name.find("frame_") + 6, 6));
    char truth_name[32];
    std::snprintf(truth_name, sizeof(truth_name), "query/%06d.png", first_frame + k);
    renamed.Add(truth_name, *trajectory.Find(name));
  }
  return renamed;
}

class BatchLocalize : public test::SharedInputsTest<BatchLocalize> {
 public:
  static constexpr const char* kDirName = "batch_localize";

  static bool BuildInputs() {
    data_ = test::TestPresetDataset();  // shared with the other e2e tests
    const fs::path frames = data_ / "images" / "query" / "%06d.png";
    fs::create_directories(Dir() / "videos");
    for (const Video& video : kVideos) {
      if (!Run(StrCat("ffmpeg -nostdin -v error -framerate 10 -start_number ", video.first_frame,
                      " -i ", Quote(frames), " -frames:v ", video.num_frames,
                      " -c:v libx264 -crf 18 -pix_fmt yuv420p ",
                      Quote(Dir() / "videos" / StrCat(video.id, ".mp4"))))) {
        return false;
      }
    }
    // A video cut short: its header (the mp4's moov atom) is never reached.
    const std::string bytes = ReadFileContents(Dir() / "videos" / "entry.mp4");
    std::ofstream(Dir() / "videos" / "cut.mp4", std::ios::binary) << bytes.substr(0, 20000);
    std::ofstream(Dir() / "later_anchors.txt") << "query/frame_000000.png\n";
    // Paths relative to the manifest's folder.
    std::ofstream(Dir() / "manifest.tsv") << "id\tpath\tanchors\n"
                                          << "entry\tvideos/entry.mp4\n"
                                          << "cut\tvideos/cut.mp4\t-\n"
                                          << "later\tvideos/later.mp4\tlater_anchors.txt\n";
    reference_hash_ = test::HashFile(data_ / "database.db");
    if (!Run(StrCat("ANCHORLOC_BIN=", Quote(test::CommandPath("anchor_detect").parent_path()),
                    " bash ", Quote(Script("make_reference_dir.sh")), " ", Quote(data_), " ",
                    Quote(Dir() / "REF"),
                    " --num_threads 1 --AnchorDetector.epochs 4 --AnchorDetector.image_size 64"))) {
      return false;
    }
    ref_dir_hash_ = test::HashFile(Dir() / "REF" / "database.db");
    local_ = Batch(StrCat("--output_path ", Quote(Dir() / "local"), " --jobs 2"));
    Log()->append(local_.output);
    return true;
  }

  static fs::path Script(const std::string& name) { return test::SourceRoot() / "scripts" / name; }

  // batch_localize.sh on the manifest and REF_DIR with `arguments`.
  static test::CommandResult Batch(const std::string& arguments) {
    return test::RunCommand(StrCat(
        "ANCHORLOC_BIN=", Quote(test::CommandPath("anchor_register").parent_path()), " bash ",
        Quote(Script("batch_localize.sh")), " --manifest ", Quote(Dir() / "manifest.tsv"),
        " --reference_dir ", Quote(Dir() / "REF"), kBatchOptions, " ", arguments));
  }

  // Checks a batch output: the two videos localized (registered within
  // 0.5 mm of the truth, none wrong), the cut one failed with the decoder's
  // message, the summary and its page.
  static void ExpectBatchOutput(const fs::path& out) {
    const std::map<std::string, SummaryRow> summary = ReadSummary(out / "summary.csv");
    ASSERT_EQ(summary.size(), 3u);
    const Trajectory truth = ReadTrajectory(data_ / "ground_truth");
    for (const Video& video : kVideos) {
      SCOPED_TRACE(video.id);
      const SummaryRow& row = summary.at(video.id);
      EXPECT_EQ(row.at("status"), "ok");
      EXPECT_EQ(row.at("frames"), std::to_string(video.num_frames));
      // Seen: 12 of 12 registered for both.
      EXPECT_GE(std::stoi(row.at("registered")), video.num_frames - 2);
      EXPECT_EQ(row.at("anchors_listed"), std::string(video.id) == "entry" ? "3" : "1");
      EXPECT_GE(std::stoi(row.at("anchors_registered")), 1);
      EXPECT_TRUE(fs::is_regular_file(out / "videos" / video.id / "frame_times.txt"));
      const Trajectory estimate =
          AsQueryFrames(ReadTrajectory(out / "videos" / video.id / "registered" / "trajectory.txt"),
                        video.first_frame);
      std::vector<std::string> frames;
      for (const std::string& name : estimate.Names()) frames.push_back(name);
      const EstimateSummary accuracy =
          EvaluateEstimate(truth, estimate, frames, EvaluationOptions(), video.id).summary;
      // The reference is in the truth's frame (build_reference.sh aligns it).
      // Seen: medians 0.1 mm.
      EXPECT_LT(accuracy.median_position_error_mm, 0.5);
      EXPECT_EQ(accuracy.num_wrong, 0u);
    }
    const SummaryRow& cut = summary.at("cut");
    EXPECT_EQ(cut.at("status"), "failed");
    EXPECT_NE(cut.at("error").find("decode_video"), std::string::npos) << cut.at("error");
    EXPECT_NE(cut.at("error").find("Invalid data found"), std::string::npos) << cut.at("error");
    EXPECT_FALSE(fs::exists(out / "videos" / "cut"));
    const std::string page = ReadFileContents(out / "summary.html");
    for (const char* text : {"videos/entry/report.txt", "videos/later/report.txt",
                             "<tr class=\"failed\">", "logs/cut.log"}) {
      EXPECT_NE(page.find(text), std::string::npos) << text;
    }
  }

  static inline fs::path data_;
  static inline uint64_t reference_hash_ = 0;
  static inline uint64_t ref_dir_hash_ = 0;
  static inline test::CommandResult local_;
};

TEST_F(BatchLocalize, LocalizesEachVideoAndReportsTheCorruptOne) {
  // Exit 2: the summary is written, and lists a failed video.
  EXPECT_EQ(local_.exit_code, 2) << local_.output;
  EXPECT_NE(local_.output.find("3 videos: 2 localized, 1 failed, 0 not run"), std::string::npos)
      << local_.output;
  ExpectBatchOutput(Dir() / "local");
  EXPECT_EQ(test::HashFile(Dir() / "REF" / "database.db"), ref_dir_hash_);
  EXPECT_EQ(test::HashFile(data_ / "database.db"), reference_hash_);
}

TEST_F(BatchLocalize, ResumeRunsOnlyWhatDidNotFinish) {
  const fs::path out = Dir() / "local";
  const uint64_t trajectory_hash =
      test::HashFile(out / "videos" / "entry" / "registered" / "trajectory.txt");
  const test::CommandResult refused = Batch(StrCat("--output_path ", Quote(out)));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.output.find("exists; pass --resume 1 to continue it"), std::string::npos)
      << refused.output;
  const test::CommandResult resumed = Batch(StrCat("--output_path ", Quote(out), " --resume 1"));
  EXPECT_EQ(resumed.exit_code, 2) << resumed.output;
  EXPECT_NE(resumed.output.find("3 videos, 2 finished before, 1 to run"), std::string::npos)
      << resumed.output;
  EXPECT_NE(resumed.output.find("cut: failed"), std::string::npos) << resumed.output;
  EXPECT_EQ(test::HashFile(out / "videos" / "entry" / "registered" / "trajectory.txt"),
            trajectory_hash);
  ExpectBatchOutput(out);
}

// A private cluster for one test: started in a short folder of /tmp (its
// sockets' paths must fit 108 bytes), stopped when the test ends.
class SlurmCluster {
 public:
  SlurmCluster() {
    char folder[] = "/tmp/anchorloc-slurm-XXXXXX";
    if (mkdtemp(folder) == nullptr) return;
    dir_ = folder;
    const test::CommandResult started =
        test::RunCommand(StrCat("bash ", Quote(test::SourceRoot() / "scripts" / "slurm_local.sh"),
                                " start ", Quote(dir_), " 2>&1 >", Quote(dir_ / "env.sh")));
    output_ = started.output;
    started_ = started.exit_code == 0;
  }
  ~SlurmCluster() {
    if (dir_.empty()) return;
    test::RunCommand(StrCat("bash ", Quote(test::SourceRoot() / "scripts" / "slurm_local.sh"),
                            " stop ", Quote(dir_)));
    std::error_code ec;
    if (std::getenv("ANCHORLOC_KEEP_TEST_DIRS") == nullptr) fs::remove_all(dir_, ec);
  }
  bool started() const { return started_; }
  const std::string& output() const { return output_; }
  fs::path conf() const { return dir_ / "slurm.conf"; }

 private:
  fs::path dir_;
  bool started_ = false;
  std::string output_;
};

TEST_F(BatchLocalize, SlurmJobArrayGivesTheLocalRunsTrajectories) {
  const SlurmCluster cluster;
  if (!cluster.started()) {
    GTEST_SKIP() << "SKIPPED: a single-node Slurm cluster could not start here "
                    "(scripts/slurm_local.sh needs root, munge and slurm-wlm):\n"
                 << cluster.output();
  }
  const fs::path out = Dir() / "slurm";
  const test::CommandResult batch = test::RunCommand(
      StrCat("SLURM_CONF=", Quote(cluster.conf()),
             " ANCHORLOC_BIN=", Quote(test::CommandPath("anchor_register").parent_path()), " bash ",
             Quote(Script("batch_localize.sh")), " --manifest ", Quote(Dir() / "manifest.tsv"),
             " --reference_dir ", Quote(Dir() / "REF"), kBatchOptions, " --output_path ",
             Quote(out), " --slurm 1 --wait 1"));
  EXPECT_EQ(batch.exit_code, 2) << batch.output;
  EXPECT_NE(batch.output.find("job array "), std::string::npos) << batch.output;
  ExpectBatchOutput(out);
  for (int task = 0; task < 3; ++task) {
    EXPECT_TRUE(fs::is_regular_file(out / "slurm" / StrCat("task_", task, ".log"))) << task;
  }
  EXPECT_TRUE(fs::is_regular_file(out / "slurm" / "summary.log"));
  // The same frames registered, at the same poses up to colmap's unseeded
  // RANSAC in matching (two local runs of one video differed by 0.026 mm).
  for (const Video& video : kVideos) {
    SCOPED_TRACE(video.id);
    const Trajectory local =
        ReadTrajectory(Dir() / "local" / "videos" / video.id / "registered" / "trajectory.txt");
    const Trajectory slurm =
        ReadTrajectory(out / "videos" / video.id / "registered" / "trajectory.txt");
    EXPECT_EQ(slurm.Names(), local.Names());
    for (const std::string& name : local.Names()) {
      if (!slurm.Contains(name)) continue;
      const double distance =
          (ProjectionCenter(*slurm.Find(name)) - ProjectionCenter(*local.Find(name))).norm();
      EXPECT_LT(distance, 0.25) << name;
    }
  }
}

TEST_F(BatchLocalize, BadManifestsGetClearErrors) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"video\tfile\nentry\tvideos/entry.mp4\n", "the header must start with id<TAB>path"},
      {"id\tpath\nentry\tvideos/entry.mp4\nentry\tvideos/later.mp4\n",
       ":3: id entry is listed twice (first on line 2)"},
      {"id\tpath\nmy video\tvideos/entry.mp4\n", "letters, digits, . _ - only"},
      {"id\tpath\nentry\n", "expected 2 to 4 tab-separated columns, got 1"},
      {"id\tpath\n", "lists no video"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path manifest = Dir() / StrCat("bad_", i, ".tsv");
    std::ofstream(manifest) << cases[i].first;
    const test::CommandResult result = test::RunCommand(StrCat(
        "bash ", Quote(Script("batch_localize.sh")), " --manifest ", Quote(manifest),
        " --reference_dir ", Quote(Dir() / "REF"), " --output_path ", Quote(Dir() / "bad_out")));
    EXPECT_EQ(result.exit_code, 1) << cases[i].first;
    EXPECT_NE(result.output.find(cases[i].second), std::string::npos)
        << cases[i].first << result.output;
    EXPECT_FALSE(fs::exists(Dir() / "bad_out")) << cases[i].first;
  }
  // A REF_DIR without what docs/batch.md lists, and bad option values.
  const std::vector<std::pair<std::string, std::string>> option_cases = {
      {" --reference_dir " + Quote(Dir() / "videos"), "has no database.db (see docs/batch.md"},
      {" --reference_dir " + Quote(Dir() / "REF") + " --jobs 0", "--jobs '0': a positive integer"},
      {" --reference_dir " + Quote(Dir() / "REF") + " --partition debug",
       "--partition and --time need --slurm 1"},
  };
  for (const auto& [options, message] : option_cases) {
    const test::CommandResult result = test::RunCommand(StrCat(
        "bash ", Quote(Script("batch_localize.sh")), " --manifest ", Quote(Dir() / "manifest.tsv"),
        options, " --output_path ", Quote(Dir() / "bad_out")));
    EXPECT_EQ(result.exit_code, 1) << options;
    EXPECT_NE(result.output.find(message), std::string::npos) << options << result.output;
    EXPECT_FALSE(fs::exists(Dir() / "bad_out")) << options;
  }
}

}  // namespace
}  // namespace anchorloc
