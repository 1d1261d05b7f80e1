// scripts/prepare_real_data.sh on a KITTI-style git mirror made here: every
// camera's rotation and centre come out as the source gives them, in the
// ground truth (TUM) and in the model (COLMAP text), whatever branch the
// rotation's quaternion takes; a pose that is not a rotation is refused.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "eval/trajectory_io.h"
#include "image/png_io.h"
#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

constexpr const char* kSequence = "KITTI_sequence_2";

// KITTI's image name of frame i ("000007.png").
std::string FrameName(size_t i) {
  std::string digits = std::to_string(i);
  return std::string(6 - std::min<size_t>(6, digits.size()), '0') + digits + ".png";
}

struct SourcePose {
  Eigen::Matrix3d world_from_cam;
  Eigen::Vector3d centre;  // metres
};

// Rotations about every axis direction, by angles up to 179 degrees, so
// that the quaternion's four branches (largest of the trace and the three
// diagonal terms) each come with either sign of its w.
std::vector<SourcePose> SourcePoses() {
  const std::vector<std::pair<Eigen::Vector3d, double>> axis_angles = {
      {Eigen::Vector3d::UnitZ(), 0.0},       {Eigen::Vector3d(0, 1, 0), 150.0},
      {Eigen::Vector3d(0, -1, 0), 150.0},    {Eigen::Vector3d(-1, 0, 0), 170.0},
      {Eigen::Vector3d(1, 0, 0), 100.0},     {Eigen::Vector3d(0, 0, -1), 179.0},
      {Eigen::Vector3d(-1, 1, -0.5), 130.0}, {Eigen::Vector3d(0.3, -0.2, 1), 20.0},
      {Eigen::Vector3d(1, -1, 1), 175.0},    {Eigen::Vector3d(-0.2, -1, 0.4), 95.0}};
  std::vector<SourcePose> poses;
  for (size_t i = 0; i < axis_angles.size(); ++i) {
    const Eigen::AngleAxisd rotation(axis_angles[i].second * M_PI / 180.0,
                                     axis_angles[i].first.normalized());
    poses.push_back(
        {rotation.toRotationMatrix(), Eigen::Vector3d(0.5 * i, -0.25 * i, 1.0 + 0.75 * i)});
  }
  return poses;
}

// A mirror holding VisualOdometry/<kSequence>/ (image_l/*.png, calib.txt,
// poses.txt) with `poses`, committed, as prepare_real_data.sh reads it.
void WriteKittiMirror(const fs::path& repo, const std::vector<SourcePose>& poses) {
  const fs::path tree = repo / "VisualOdometry" / kSequence;
  fs::create_directories(tree / "image_l");
  Bitmap image(32, 24, 1);
  for (int row = 0; row < image.height; ++row) {
    for (int column = 0; column < image.width; ++column) image.At(column, row) = 8 * column;
  }
  std::ofstream poses_file(tree / "poses.txt");
  poses_file.precision(17);
  for (size_t i = 0; i < poses.size(); ++i) {
    WritePng(image, tree / "image_l" / FrameName(i));
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) poses_file << poses[i].world_from_cam(r, c) << ' ';
      poses_file << poses[i].centre(r) << (r < 2 ? ' ' : '\n');
    }
  }
  poses_file.close();
  std::ofstream(tree / "calib.txt") << "P0: 30 0 15.5 0 0 30 11.5 0 0 0 1 0\n";
  const test::CommandResult git = test::RunCommand(
      StrCat("cd ", Quote(repo), " && git init -q && git add -A && git -c user.name=test -c ",
             "user.email=test@localhost commit -qm data"));
  ASSERT_EQ(git.exit_code, 0) << git.output;
}

test::CommandResult PrepareRealData(const fs::path& repo, const fs::path& output) {
  return test::RunCommand(StrCat(
      "bash ", Quote(test::SourceRoot() / "scripts" / "prepare_real_data.sh"), " --output_path ",
      Quote(output), " --kitti_git_dir ", Quote(repo / ".git"), " ", kSequence, " 2>&1"));
}

TEST(PrepareRealData, WritesEveryRotationAndCentreAsTheSourceGivesThem) {
  test::TempDir dir("prepare_real_data_poses");
  const std::vector<SourcePose> poses = SourcePoses();
  WriteKittiMirror(dir / "repo", poses);
  const test::CommandResult result = PrepareRealData(dir / "repo", dir / "data");
  ASSERT_EQ(result.exit_code, 0) << result.output;

  // Both files hold cam_from_world poses once read; the script writes 12
  // decimals of the quaternion and 6 of the centre (mm): tolerances 1e-9
  // on the rotation matrix, 1e-5 mm on the centre.
  const fs::path folder = dir / "data" / kSequence;
  for (const fs::path& path : {folder / "ground_truth.txt", folder}) {
    SCOPED_TRACE(path.string());
    const Trajectory trajectory = ReadTrajectory(path);
    ASSERT_EQ(trajectory.Size(), poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      const std::string name = FrameName(i);
      const Rigid3d* cam_from_world = trajectory.Find(name);
      ASSERT_NE(cam_from_world, nullptr) << name;
      const Eigen::Matrix3d world_from_cam =
          cam_from_world->rotation.toRotationMatrix().transpose();
      EXPECT_LT((world_from_cam - poses[i].world_from_cam).cwiseAbs().maxCoeff(), 1e-9) << name;
      const Eigen::Vector3d centre_mm = -(world_from_cam * cam_from_world->translation);
      EXPECT_LT((centre_mm - 1000.0 * poses[i].centre).norm(), 1e-5) << name;
    }
  }
}

TEST(PrepareRealData, RefusesAPoseThatIsNotARotation) {
  test::TempDir dir("prepare_real_data_not_a_rotation");
  std::vector<SourcePose> poses = SourcePoses();
  poses[3].world_from_cam.col(1) *= 1.01;  // a scaled axis
  WriteKittiMirror(dir / "repo", poses);
  const test::CommandResult result = PrepareRealData(dir / "repo", dir / "data");
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.output.find("the rotation of 000003.png is not orthonormal"), std::string::npos)
      << result.output;
  EXPECT_FALSE(fs::exists(dir / "data" / kSequence));
}

}  // namespace
}  // namespace anchorloc
