// sequential_register killed with SIGKILL and resumed with --resume 1 must
// end as the uninterrupted run: the same registered frames and the same
// poses. Inputs are real: a rendered inspection, colmap feature_extractor +
// sequential_matcher + mapper on the reference passes, anchor_register on
// the labelled anchors. Also: the same run on 1 and 2 threads writes
// identical files.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "anchors/anchor_io.h"
#include "e2e/labelled_anchors.h"
#include "geometry/rigid3.h"
#include "scene/reconstruction_io.h"
#include "sfm/registration_checkpoint.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::CommandPath;
using test::Quote;
using test::ShellQuote;

// Frames between checkpoints.
constexpr int kCheckpointInterval = 3;
// Poses of the resumed run may differ from the uninterrupted one by this (mm).
constexpr double kMaxPositionDifferenceMm = 1e-6;
constexpr double kMaxRotationDifferenceRad = 1e-9;

// A child process running one of our commands, stdout and stderr to a log.
class Child {
 public:
  Child(const std::vector<std::string>& arguments, const fs::path& log_path) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> argv;
      for (const std::string& argument : arguments)
        argv.push_back(const_cast<char*>(argument.c_str()));
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !waited_) Kill();
  }
  bool Running() {
    if (waited_) return false;
    const pid_t done = ::waitpid(pid_, &status_, WNOHANG);
    if (done == pid_) waited_ = true;
    return !waited_;
  }
  void Kill() {
    if (!Running()) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status_, 0);
    waited_ = true;
  }
  int Wait() {
    if (!waited_) ::waitpid(pid_, &status_, 0);
    waited_ = true;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }
  bool KilledBySigkill() const {
    return waited_ && WIFSIGNALED(status_) && WTERMSIG(status_) == SIGKILL;
  }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool waited_ = false;
};

class ResumeTest : public test::SharedInputsTest<ResumeTest> {
 public:
  static constexpr const char* kDirName = "resume";

  static bool BuildInputs() {
    const fs::path data = Dir() / "data";
    // The query moves slower (24 frames over the same sweep), so that
    // several checkpoints come.
    if (!Run(test::SmallInspectionCommand(
            data, "--Db1.num_frames 14 --Db2.num_frames 14 --Query.num_frames 24"))) {
      return false;
    }
    if (!test::BuildSmallColmapReference(data, Dir(), 512, Log())) return false;
    num_frames_ = ReadLines(Dir() / "frames.txt").size();
    const fs::path sparse = Dir() / "sparse";
    // Anchors: the first 2 labelled query frames that see the insert point,
    // matched with the reference frames labelled so.
    test::WriteLabelledAnchors(data / "anchor_labels.txt", 2, Dir());
    if (!Run(StrCat(Quote(CommandPath("anchor_register")), " --database_path ", Quote(Database()),
                    " --reference_path ", Quote(sparse / "0"), " --anchor_list_path ",
                    Quote(Dir() / "anchors.txt"), " --place_image_list_path ",
                    Quote(Dir() / "place_images.txt"), " --output_path ", Quote(Augmented())))) {
      return false;
    }
    const auto start = std::chrono::steady_clock::now();
    // Arguments() starts with argv[0], the command itself.
    std::vector<std::string> words;
    for (const std::string& argument : Arguments(Dir() / "full", 2)) {
      words.push_back(ShellQuote(argument));
    }
    if (!Run(Join(words, " "))) return false;
    full_run_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return true;
  }

  static std::string Join(const std::vector<std::string>& parts, const std::string& glue) {
    std::string joined;
    for (size_t i = 0; i < parts.size(); ++i) joined += (i > 0 ? glue : "") + parts[i];
    return joined;
  }

  // sequential_register's arguments (argv[0] first) for output `out`.
  static std::vector<std::string> Arguments(const fs::path& out, int num_threads,
                                            bool resume = false) {
    return {CommandPath("sequential_register").string(),
            "--database_path",
            Database().string(),
            "--input_path",
            Augmented().string(),
            "--image_list_path",
            (Dir() / "frames.txt").string(),
            "--output_path",
            out.string(),
            "--resume",
            resume ? "1" : "0",
            "--SequentialRegistration.checkpoint_interval",
            std::to_string(kCheckpointInterval),
            "--SequentialRegistration.num_threads",
            std::to_string(num_threads)};
  }

  static fs::path Database() { return Dir() / "data" / "database.db"; }
  static fs::path Augmented() { return Dir() / "augmented"; }

  // num_done of the checkpoint beside `out`, or 0 if there is none yet.
  static size_t CheckpointDone(const fs::path& out) {
    const fs::path state = fs::path(out.string() + ".checkpoint") / "state.txt";
    std::error_code ec;
    if (!fs::exists(state, ec)) return 0;
    try {
      return ReadRegistrationState(state).num_done;
    } catch (const Error&) {
      return 0;  // renamed away while reading
    }
  }

  // Starts a run into `out` and SIGKILLs it once a checkpoint with more than
  // `min_done` frames done exists, `delay_ms` later; returns that num_done
  // (0 if the run ended before).
  static size_t RunAndKill(const fs::path& out, size_t min_done, int delay_ms) {
    Child child(Arguments(out, 2), Dir() / (out.filename().string() + ".log"));
    size_t done = 0;
    while (child.Running()) {
      done = CheckpointDone(out);
      if (done > min_done) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (!child.Running()) return 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    child.Kill();
    EXPECT_TRUE(child.KilledBySigkill());
    return done;
  }

  // Compares a resumed output with the uninterrupted one: registered names,
  // poses to kMaxPositionDifferenceMm, and whether images.bin is identical.
  static void ExpectSameAsFull(const fs::path& out) {
    const fs::path full = Dir() / "full";
    const Reconstruction a = ReadReconstruction(full);
    const Reconstruction b = ReadReconstruction(out);
    std::vector<std::string> names_a, names_b;
    for (const image_t id : a.ImageIds()) names_a.push_back(a.GetImage(id).name);
    for (const image_t id : b.ImageIds()) names_b.push_back(b.GetImage(id).name);
    std::sort(names_a.begin(), names_a.end());
    std::sort(names_b.begin(), names_b.end());
    EXPECT_EQ(names_a, names_b);
    double worst_mm = 0.0;
    for (const image_t id : a.ImageIds()) {
      const Image* other = b.FindImageWithName(a.GetImage(id).name);
      if (other == nullptr) continue;
      const Rigid3d& pa = a.GetImage(id).cam_from_world;
      const Rigid3d& pb = other->cam_from_world;
      worst_mm = std::max(worst_mm, (ProjectionCenter(pa) - ProjectionCenter(pb)).norm());
      EXPECT_LT(pa.rotation.angularDistance(pb.rotation), kMaxRotationDifferenceRad)
          << a.GetImage(id).name;
    }
    EXPECT_LE(worst_mm, kMaxPositionDifferenceMm);
    EXPECT_EQ(a.NumPoints3D(), b.NumPoints3D());
    // The TUM trajectory lists the same frames; images.bin is expected identical.
    EXPECT_EQ(ReadLines(full / "trajectory.txt").size(), ReadLines(out / "trajectory.txt").size());
    EXPECT_TRUE(test::FilesIdentical(full / "images.bin", out / "images.bin"));
    EXPECT_TRUE(test::FilesIdentical(full / "points3D.bin", out / "points3D.bin"));
    std::cout << out.filename().string() << ": " << names_b.size()
              << " images, largest camera centre difference " << worst_mm << " mm\n";
  }

  // Kills a run as given, resumes it and compares it with the uninterrupted run.
  void KillResumeCompare(const std::string& name, size_t min_done, int delay_ms) {
    const fs::path out = Dir() / name;
    const size_t killed_at = RunAndKill(out, min_done, delay_ms);
    ASSERT_GT(killed_at, 0u) << "the run ended before the checkpoint";
    ASSERT_FALSE(fs::exists(out)) << "a killed run left " << out;
    const auto start = std::chrono::steady_clock::now();
    Child resumed(Arguments(out, 2, /*resume=*/true), Dir() / (name + ".log"));
    ASSERT_EQ(resumed.Wait(), 0) << ReadFileContents(Dir() / (name + ".log"));
    const double resume_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string log = ReadFileContents(Dir() / (name + ".log"));
    EXPECT_NE(log.find("resuming from"), std::string::npos) << log;
    EXPECT_FALSE(fs::exists(out.string() + ".checkpoint")) << "the checkpoint was not removed";
    // The killed run's OUT.tmp-<pid>-* went when the resumed run claimed OUT.
    for (const auto& entry : fs::directory_iterator(Dir())) {
      EXPECT_FALSE(StringStartsWith(entry.path().filename().string(), name + ".tmp-"))
          << entry.path();
    }
    std::cout << name << ": killed after a checkpoint at " << killed_at << " of " << num_frames_
              << " frames (+" << delay_ms << " ms); resumed in " << resume_s
              << " s (uninterrupted: " << full_run_s_ << " s)\n";
    ExpectSameAsFull(out);
  }

  static size_t num_frames_;
  static double full_run_s_;
};

size_t ResumeTest::num_frames_ = 0;
double ResumeTest::full_run_s_ = 0.0;

TEST_F(ResumeTest, UninterruptedRunRegistersMostFrames) {
  const Reconstruction full = ReadReconstruction(Dir() / "full");
  size_t num_query = 0;
  for (const image_t id : full.ImageIds()) {
    num_query += StringStartsWith(full.GetImage(id).name, "query/") ? 1 : 0;
  }
  // Without registered frames the comparisons below would prove little.
  EXPECT_GE(num_query * 10, num_frames_ * 8) << num_query << " of " << num_frames_;
  EXPECT_FALSE(fs::exists(Dir() / "full.checkpoint"));
}

TEST_F(ResumeTest, KilledAfterTheFirstCheckpoint) { KillResumeCompare("first", 0, 0); }

TEST_F(ResumeTest, KilledAfterTheSecondCheckpoint) {
  KillResumeCompare("second", kCheckpointInterval + 1, 0);
}

TEST_F(ResumeTest, KilledBetweenCheckpoints) { KillResumeCompare("between", 0, 150); }

TEST_F(ResumeTest, KilledTwice) {
  const fs::path out = Dir() / "twice";
  ASSERT_GT(RunAndKill(out, 0, 0), 0u);
  // The second run resumes and is killed at a later checkpoint.
  {
    const size_t first = CheckpointDone(out);
    Child child(Arguments(out, 2, /*resume=*/true), Dir() / "twice.log");
    while (child.Running() && CheckpointDone(out) <= first) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_TRUE(child.Running()) << "the resumed run ended before its next checkpoint";
    child.Kill();
  }
  Child resumed(Arguments(out, 2, /*resume=*/true), Dir() / "twice.log");
  ASSERT_EQ(resumed.Wait(), 0) << ReadFileContents(Dir() / "twice.log");
  ExpectSameAsFull(out);
}

// Determinism: the same inputs on 1 thread give the files of the 2-thread run.
TEST_F(ResumeTest, ThreadCountDoesNotChangeTheOutput) {
  const fs::path out = Dir() / "one_thread";
  Child child(Arguments(out, 1), Dir() / "one_thread.log");
  ASSERT_EQ(child.Wait(), 0) << ReadFileContents(Dir() / "one_thread.log");
  for (const char* file : {"cameras.bin", "images.bin", "points3D.bin", "trajectory.txt"}) {
    EXPECT_TRUE(test::FilesIdentical(Dir() / "full" / file, out / file)) << file;
  }
}

}  // namespace
}  // namespace anchorloc
