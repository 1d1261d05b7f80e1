#include "eval/trajectory_io.h"

#include <fstream>

#include <gtest/gtest.h>

#include "eval/eval_test_util.h"
#include "scene/reconstruction_io.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

// Poses read back from TUM differ from the written ones only by the
// centre/rotation conversion: relative 1e-12 on values of order 100.
constexpr double kRoundTripTolerance = 1e-12;

void ExpectSamePoses(const Trajectory& a, const Trajectory& b, double tolerance) {
  ASSERT_EQ(a.Names(), b.Names());
  for (const std::string& name : a.Names()) {
    const Rigid3d& pose_a = *a.Find(name);
    const Rigid3d& pose_b = *b.Find(name);
    EXPECT_LT((ProjectionCenter(pose_a) - ProjectionCenter(pose_b)).norm(), tolerance) << name;
    EXPECT_LT(pose_a.rotation.angularDistance(pose_b.rotation), tolerance) << name;
  }
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// Message of the anchorloc::Error thrown by reading `text` as a TUM file.
std::string ReadError(const test::TempDir& dir, const std::string& text) {
  const fs::path path = dir / "bad.txt";
  WriteText(path, text);
  try {
    ReadTumTrajectory(path);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

TEST(TumTrajectory, RoundTripKeepsOrderAndPoses) {
  test::TempDir dir("tum");
  const Trajectory trajectory = test::MakeHelixTrajectory(50);
  WriteTumTrajectory(trajectory, dir / "a.txt");
  const Trajectory read = ReadTumTrajectory(dir / "a.txt");
  ExpectSamePoses(trajectory, read, kRoundTripTolerance);
}

TEST(TumTrajectory, CommentsFollowTheHeaderAndAreSkippedOnReading) {
  test::TempDir dir("tum_comments");
  const Trajectory trajectory = test::MakeHelixTrajectory(5);
  WriteTumTrajectory(trajectory, dir / "a.txt", {"track: 5 frames trusted", "unconfirmed: x"});
  const std::vector<std::string> lines = ReadLines(dir / "a.txt");
  ASSERT_EQ(lines.size(), 2u + 2u + 5u);
  EXPECT_EQ(lines[2], "# track: 5 frames trusted");
  EXPECT_EQ(lines[3], "# unconfirmed: x");
  ExpectSamePoses(trajectory, ReadTumTrajectory(dir / "a.txt"), kRoundTripTolerance);
  EXPECT_THROW(WriteTumTrajectory(trajectory, dir / "b.txt", {"two\nlines"}), Error);
}

TEST(TumTrajectory, FieldsAreCentreAndWorldFromCam) {
  test::TempDir dir("tum");
  // 90 degrees about z: qz = qw = sqrt(1/2); the camera centre is (1, 2, 3).
  WriteText(dir / "t.txt", "# comment\n\n  17 1 2 3 0 0 0.7071067811865476 0.7071067811865476  \n");
  const Trajectory trajectory = ReadTumTrajectory(dir / "t.txt");
  ASSERT_EQ(trajectory.Size(), 1u);
  const Rigid3d& cam_from_world = *trajectory.Find("17");
  EXPECT_LT((ProjectionCenter(cam_from_world) - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  // world_from_cam maps the camera x axis onto world y.
  const Eigen::Vector3d x_in_world = cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitX();
  EXPECT_LT((x_in_world - Eigen::Vector3d::UnitY()).norm(), 1e-12);
}

TEST(TumTrajectory, NormalizesQuaternions) {
  test::TempDir dir("tum");
  WriteText(dir / "t.txt", "a 0 0 0 0 0 0 2\n");
  const Trajectory trajectory = ReadTumTrajectory(dir / "t.txt");
  EXPECT_NEAR(trajectory.Find("a")->rotation.norm(), 1.0, 1e-15);
}

// Found by fuzzing: coefficients whose squared norm overflows normalized to a
// zero quaternion, which the file written back could not be read from.
TEST(TumTrajectory, HugeQuaternionsNormalizeAndHugeCentresAreRefused) {
  test::TempDir dir("tum");
  WriteText(dir / "t.txt", "a 1 2 3 0 0 1e308 1e308\n");
  const Trajectory trajectory = ReadTumTrajectory(dir / "t.txt");
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(trajectory.Find("a")->rotation.inverse().angularDistance(expected), 1e-12);
  WriteTumTrajectory(trajectory, dir / "u.txt");
  ExpectSamePoses(trajectory, ReadTumTrajectory(dir / "u.txt"), kRoundTripTolerance);
  EXPECT_NE(ReadError(dir, "b 1e301 0 0 0 0 0 1\n").find("line 1: tx '1e301' exceeds 1e+300"),
            std::string::npos);
}

TEST(TumTrajectory, MalformedLinesNameFileAndLine) {
  test::TempDir dir("tum");
  const std::string good = "a 0 0 0 0 0 0 1\n";
  EXPECT_NE(ReadError(dir, good + "b 0 0 0 0 0 1\n").find("bad.txt: line 2: expected 8 fields"),
            std::string::npos);
  EXPECT_NE(ReadError(dir, good + "b 0 x 0 0 0 0 1\n").find("line 2: ty 'x' is not a number"),
            std::string::npos);
  EXPECT_NE(ReadError(dir, "b 0 0 0 0 0 0 1e\n").find("qw '1e' is not a number"),
            std::string::npos);
  EXPECT_NE(ReadError(dir, "b 0 0 nan 0 0 0 1\n").find("tz 'nan' is not finite"),
            std::string::npos);
  EXPECT_NE(ReadError(dir, "b 0 0 0 0 0 0 0\n").find("line 1: quaternion has zero norm"),
            std::string::npos);
  EXPECT_NE(ReadError(dir, good + "# c\n" + good).find("line 3: frame name 'a' appears twice"),
            std::string::npos);
  EXPECT_EQ(ReadError(dir, good), "");
}

TEST(TumTrajectory, WriterRejectsNamesTumCannotHold) {
  test::TempDir dir("tum");
  for (const std::string name : {"with space.png", "#comment"}) {
    Trajectory trajectory;
    trajectory.Add(name, Rigid3d());
    EXPECT_THROW(WriteTumTrajectory(trajectory, dir / "t.txt"), Error) << name;
  }
}

TEST(ReadTrajectory, ModelFolderAndTumFileGiveTheSamePoses) {
  test::TempDir dir("tum");
  const Trajectory trajectory = test::MakeHelixTrajectory(30);
  // Image ids unrelated to the names: pairing must not depend on them.
  const Reconstruction reconstruction = test::MakeReconstruction(trajectory, 100, 7);
  fs::create_directories(dir / "bin");
  fs::create_directories(dir / "txt");
  WriteReconstructionBinary(reconstruction, dir / "bin");
  WriteReconstructionText(reconstruction, dir / "txt");
  WriteTumTrajectory(trajectory, dir / "t.tum");
  const Trajectory from_bin = ReadTrajectory(dir / "bin");
  const Trajectory from_txt = ReadTrajectory(dir / "txt");
  const Trajectory from_tum = ReadTrajectory(dir / "t.tum");
  ExpectSamePoses(trajectory, from_bin, 1e-15);
  // COLMAP's text format writes 17 significant digits.
  ExpectSamePoses(trajectory, from_txt, kRoundTripTolerance);
  ExpectSamePoses(trajectory, from_tum, kRoundTripTolerance);
}

TEST(ReadTrajectory, MissingPathAndDuplicateNamesThrow) {
  test::TempDir dir("tum");
  EXPECT_THROW(ReadTrajectory(dir / "nothing"), Error);
  Reconstruction reconstruction = test::MakeReconstruction(test::MakeHelixTrajectory(2));
  Image duplicate = reconstruction.GetImage(1);
  duplicate.image_id = 9;
  reconstruction.AddImage(duplicate);
  try {
    TrajectoryFromReconstruction(reconstruction, "model");
    FAIL() << "duplicate names accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("appears twice"), std::string::npos);
  }
}

}  // namespace
}  // namespace anchorloc

namespace anchorloc {
namespace {

TEST(ImageList, TrimsSkipsCommentsAndRejectsDuplicates) {
  test::TempDir dir("list");
  std::ofstream(dir / "list.txt") << "# frames\n  a.png \n\nb.png\r\n";
  EXPECT_EQ(ReadImageList(dir / "list.txt"), std::vector<std::string>({"a.png", "b.png"}));
  std::ofstream(dir / "dup.txt") << "a.png\nb.png\na.png\n";
  try {
    ReadImageList(dir / "dup.txt");
    FAIL() << "duplicate accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("line 3: image 'a.png' already listed on line 1"),
              std::string::npos)
        << error.what();
  }
  EXPECT_THROW(ReadImageList(dir / "missing.txt"), Error);
}

}  // namespace
}  // namespace anchorloc
