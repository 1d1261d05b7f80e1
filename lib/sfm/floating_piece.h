// Bridging (issue #16): frames that the reference cannot place one at a time
// are registered against each other as a floating piece, in its own frame and
// scale (a two-view start from the essential matrix, then P3P for each
// further frame on the piece's points, with triangulation in between: the
// incremental scheme of Schonberger & Frahm, "Structure-from-Motion
// Revisited", CVPR 2016, on a few frames). The piece is then placed as a
// whole: a similarity from 3 of its points to the world points their
// keypoints correspond to (Umeyama), in RANSAC scored by the reprojection of
// all those correspondences in all the piece's frames, so that evidence too
// thin for any one frame adds up over the piece.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "estimators/relative_pose.h"
#include "estimators/triangulation.h"
#include "features/types.h"
#include "geometry/rigid3.h"
#include "geometry/sim3.h"
#include "scene/camera.h"
#include "sfm/frame_pose.h"

namespace anchorloc {

// One frame of a piece: its camera (not owned) and keypoints (pixels).
struct PieceFrame {
  const Camera* camera = nullptr;
  std::vector<Eigen::Vector2d> keypoints;
};

// Matches between frames frame1 and frame2 (indices into the frames).
struct PieceMatches {
  size_t frame1 = 0;
  size_t frame2 = 0;
  std::vector<FeatureMatch> matches;
};

struct FloatingPieceOptions {
  // The first pair: relative pose, and its points' median triangulation
  // angle at least this (degrees): a shorter baseline leaves depth unknown.
  RelativePoseOptions initial_pose;
  double min_initial_angle_deg = 2.0;
  // Pairs tried as the first pair, the most matches first.
  int max_initial_pairs = 10;
  // A further frame: P3P RANSAC on the piece's points.
  FramePoseOptions pose;
  TriangulationOptions triangulation;

  FloatingPieceOptions();
  bool Check() const;
};

struct FloatingPiece {
  // Per input frame: its pose in the piece, if it joined.
  std::vector<std::optional<Rigid3d>> cams_from_piece;
  size_t num_frames = 0;  // that joined
  // Triangulated points and, per point, its (frame, keypoint) observations.
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<std::pair<size_t, point2D_t>>> tracks;
};

// The piece of `frames` from their pairwise matches; nullopt if no pair
// starts one. Frames that do not join have no pose. Throws anchorloc::Error
// on invalid options, a frame without camera or a match out of range.
std::optional<FloatingPiece> BuildFloatingPiece(const std::vector<PieceFrame>& frames,
                                                const std::vector<PieceMatches>& matches,
                                                const FloatingPieceOptions& options);

// A keypoint of a piece frame that corresponds to a world point.
struct PieceWorldCorrespondence {
  size_t frame = 0;
  point2D_t point2D_idx = 0;
  Eigen::Vector3d world_point = Eigen::Vector3d::Zero();
};

struct PiecePlacementOptions {
  // Reprojection threshold (pixels) of a correspondence in its frame.
  double max_error_px = 8.0;
  // Fewest correspondences over the whole piece for a placement.
  size_t min_num_inliers = 30;
  // RANSAC: the worst inlier ratio planned for, trial bounds and seed.
  double min_inlier_ratio = 0.1;
  size_t max_num_trials = 5000;
  int64_t random_seed = 0;

  bool Check() const;
};

struct PiecePlacement {
  Sim3d world_from_piece;
  // Per input frame that joined the piece: its world pose.
  std::vector<std::optional<Rigid3d>> cams_from_world;
  std::vector<char> inlier_mask;  // per correspondence
  size_t num_inliers = 0;
  // Inliers per frame (input order).
  std::vector<size_t> num_frame_inliers;
};

// The similarity that puts the piece where its correspondences' world points
// reproject best; nullopt below min_num_inliers. Correspondences of frames
// outside the piece or of keypoints with no piece point are ignored.
std::optional<PiecePlacement> PlacePiece(
    const FloatingPiece& piece, const std::vector<PieceFrame>& frames,
    const std::vector<PieceWorldCorrespondence>& correspondences,
    const PiecePlacementOptions& options);

// cam_from_world of a camera at cam_from_piece once the piece is placed by
// world_from_piece (the similarity's scale leaves the rotation and the image
// unchanged and scales the translation).
Rigid3d CamFromWorld(const Rigid3d& cam_from_piece, const Sim3d& world_from_piece);

}  // namespace anchorloc
