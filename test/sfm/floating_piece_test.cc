#include "sfm/floating_piece.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "util/error.h"

namespace anchorloc {
namespace {

// Eight frames 2 mm apart along x, 40 to 60 mm from a wall of 600 points,
// each turned by up to 2 degrees; keypoints are the visible points'
// projections with 0.3 px noise. Matches join each frame with the next two.
// Each frame has 20 world correspondences: 12 with its keypoints' true
// points and 8 with the copy of the part 41 mm along x (a repeated part), too
// few for any one frame's pose (30). A ninth frame matches nothing.
struct PieceScene {
  Camera camera = Camera::Create(1, CameraModelId::kSimplePinhole, 300.0, 320, 240);
  std::vector<Rigid3d> truth;
  std::vector<PieceFrame> frames;
  std::vector<std::vector<int>> keypoint_point;  // per frame: the point of each keypoint
  std::vector<PieceMatches> matches;
  std::vector<PieceWorldCorrespondence> correspondences;
  std::vector<char> is_true;  // per correspondence
};

const Eigen::Vector3d kCopyOffset(41.0, 0.0, 0.0);

PieceScene MakePieceScene() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-40.0, 60.0), uy(-30.0, 30.0), uz(40.0, 60.0),
      turn(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Eigen::Vector3d> points(600);
  for (Eigen::Vector3d& point : points) point = Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
  PieceScene scene;
  for (int f = 0; f < 9; ++f) {
    const Eigen::Quaterniond rotation(
        Eigen::AngleAxisd(turn(rng) * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(turn(rng) * M_PI / 180.0, Eigen::Vector3d::UnitX()));
    const Eigen::Vector3d center(2.0 * f, 0.0, 0.0);
    scene.truth.emplace_back(rotation, -(rotation * center));
    PieceFrame frame;
    frame.camera = &scene.camera;
    std::vector<int> seen;
    for (size_t p = 0; p < points.size(); ++p) {
      const Eigen::Vector3d in_cam = scene.truth.back() * points[p];
      const Eigen::Vector2d pixel = scene.camera.ImgFromCam(in_cam);
      if (in_cam.z() <= 0 || pixel.x() < 0 || pixel.x() > 320 || pixel.y() < 0 || pixel.y() > 240) {
        continue;
      }
      frame.keypoints.push_back(pixel + Eigen::Vector2d(noise(rng), noise(rng)));
      seen.push_back(static_cast<int>(p));
    }
    scene.frames.push_back(frame);
    scene.keypoint_point.push_back(seen);
    int num_true = 0, num_copy = 0;
    for (point2D_t k = 0; k < seen.size() && f < 8; k += 5) {
      const bool real = num_true < 12;
      if (!real && num_copy >= 8) break;
      scene.correspondences.push_back(
          {static_cast<size_t>(f), k,
           points[seen[k]] + (real ? Eigen::Vector3d::Zero() : kCopyOffset)});
      scene.is_true.push_back(real ? 1 : 0);
      (real ? num_true : num_copy) += 1;
    }
  }
  for (size_t f = 0; f < 8; ++f) {
    for (size_t g = f + 1; g < std::min<size_t>(f + 3, 8); ++g) {
      PieceMatches pair{f, g, {}};
      for (point2D_t i = 0; i < scene.keypoint_point[f].size(); ++i) {
        for (point2D_t j = 0; j < scene.keypoint_point[g].size(); ++j) {
          if (scene.keypoint_point[f][i] == scene.keypoint_point[g][j]) {
            pair.matches.push_back({i, j});
          }
        }
      }
      scene.matches.push_back(pair);
    }
  }
  return scene;
}

TEST(FloatingPiece, FramesTooWeakAloneArePlacedTogetherOnTheTrueCopy) {
  const PieceScene scene = MakePieceScene();
  const std::optional<FloatingPiece> piece =
      BuildFloatingPiece(scene.frames, scene.matches, FloatingPieceOptions());
  ASSERT_TRUE(piece.has_value());
  EXPECT_EQ(piece->num_frames, 8u);
  EXPECT_FALSE(piece->cams_from_piece[8].has_value());  // no matches
  EXPECT_GT(piece->points.size(), 200u);

  // No frame alone: 20 correspondences, 12 true, against 30 inliers.
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  for (const PieceWorldCorrespondence& c : scene.correspondences) {
    if (c.frame != 3) continue;
    points2D.push_back(scene.frames[3].keypoints[c.point2D_idx]);
    points3D.push_back(c.world_point);
  }
  EXPECT_FALSE(EstimateFramePose(scene.camera, points2D, points3D, FramePoseOptions()));

  // Pooled: 96 true against 64 on the copy.
  const std::optional<PiecePlacement> placement =
      PlacePiece(*piece, scene.frames, scene.correspondences, PiecePlacementOptions());
  ASSERT_TRUE(placement.has_value());
  size_t true_inliers = 0, copy_inliers = 0;
  for (size_t i = 0; i < scene.correspondences.size(); ++i) {
    if (placement->inlier_mask[i]) (scene.is_true[i] ? true_inliers : copy_inliers) += 1;
  }
  EXPECT_GE(true_inliers, 90u);
  EXPECT_EQ(copy_inliers, 0u);
  EXPECT_EQ(placement->num_inliers, true_inliers);
  for (size_t f = 0; f < 8; ++f) {
    ASSERT_TRUE(placement->cams_from_world[f].has_value()) << f;
    // Within 0.3 mm and 0.2 degrees (0.3 px noise at 300 px, 50 mm away).
    EXPECT_LT((ProjectionCenter(*placement->cams_from_world[f]) - ProjectionCenter(scene.truth[f]))
                  .norm(),
              0.3)
        << f;
    EXPECT_LT(placement->cams_from_world[f]->rotation.angularDistance(scene.truth[f].rotation) *
                  180.0 / M_PI,
              0.2)
        << f;
    EXPECT_GE(placement->num_frame_inliers[f], 10u) << f;
  }
  EXPECT_FALSE(placement->cams_from_world[8].has_value());

  // Below the piece's threshold (the true ones of two frames): no placement.
  std::vector<PieceWorldCorrespondence> few;
  for (size_t i = 0; i < scene.correspondences.size(); ++i) {
    if (scene.is_true[i] && scene.correspondences[i].frame < 2)
      few.push_back(scene.correspondences[i]);
  }
  EXPECT_FALSE(PlacePiece(*piece, scene.frames, few, PiecePlacementOptions()));
}

TEST(FloatingPiece, CamFromWorldSeesThePlacedPointWhereThePieceSawIt) {
  const Rigid3d cam_from_piece(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
      Eigen::Vector3d(0.5, -0.2, 1.0));
  const Sim3d world_from_piece(
      7.5, Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0, 1, 1).normalized())),
      Eigen::Vector3d(10, 20, -5));
  const Rigid3d cam_from_world = CamFromWorld(cam_from_piece, world_from_piece);
  for (const Eigen::Vector3d& piece_point :
       {Eigen::Vector3d(0.1, 0.2, 3.0), Eigen::Vector3d(-1.0, 0.5, 5.0)}) {
    const Eigen::Vector3d in_piece_cam = cam_from_piece * piece_point;
    const Eigen::Vector3d in_world_cam = cam_from_world * (world_from_piece * piece_point);
    // The same ray, 7.5 times as far.
    EXPECT_LT((in_world_cam - 7.5 * in_piece_cam).norm(), 1e-9);
  }
}

TEST(FloatingPiece, BadInputsThrowAndUnmatchedFramesBuildNothing) {
  PieceScene scene = MakePieceScene();
  EXPECT_FALSE(BuildFloatingPiece(scene.frames, {}, FloatingPieceOptions()));
  std::vector<PieceMatches> out_of_range = {{0, 9, {}}};
  EXPECT_THROW(BuildFloatingPiece(scene.frames, out_of_range, FloatingPieceOptions()), Error);
  std::vector<PieceMatches> bad_keypoint = {{0, 1, {{100000, 0}}}};
  EXPECT_THROW(BuildFloatingPiece(scene.frames, bad_keypoint, FloatingPieceOptions()), Error);
  std::vector<PieceFrame> no_camera = scene.frames;
  no_camera[2].camera = nullptr;
  EXPECT_THROW(BuildFloatingPiece(no_camera, scene.matches, FloatingPieceOptions()), Error);
  FloatingPiece empty;
  EXPECT_THROW(PlacePiece(empty, scene.frames, scene.correspondences, PiecePlacementOptions()),
               Error);
}

}  // namespace
}  // namespace anchorloc
