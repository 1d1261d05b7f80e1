// FindConsistentAnchors: anchors registered at a repeated part of a ring (a
// copy some sectors away) are rejected by the anchors near them in time;
// groups far apart in time are judged separately.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sfm/anchor_registration.h"

namespace anchorloc {
namespace {

// A camera on a ring of radius 130 mm at `angle_deg` round the z axis,
// looking along the tangent; its points lie ~30 mm away.
AnchorPose RingAnchor(size_t frame_index, double angle_deg) {
  const Eigen::AngleAxisd about_ring(angle_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ());
  // World from camera: the camera looks along +y at angle 0, from (130, 0, 40).
  const Eigen::Matrix3d axes =
      (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();  // columns: x, y, z of cam
  const Eigen::Matrix3d world_from_cam = about_ring.toRotationMatrix() * axes;
  const Eigen::Vector3d center = about_ring * Eigen::Vector3d(130.0, 0.0, 40.0);
  AnchorPose anchor;
  anchor.frame_index = frame_index;
  anchor.cam_from_world.rotation = Eigen::Quaterniond(world_from_cam.transpose());
  anchor.cam_from_world.translation = -(world_from_cam.transpose() * center);
  anchor.scene_depth = 30.0;
  anchor.num_inliers = 100;
  return anchor;
}

TEST(FindConsistentAnchors, RejectsPosesAtARepeatedPart) {
  const AnchorConsistencyOptions options;  // 10 frames, 10 deg, 0.5 x depth
  std::vector<AnchorPose> anchors;
  // The pass start: frames 0..19, 0.6 degrees a frame; frames 5 and 12 are
  // placed at the copy 3 sectors (54 deg) away, 9 one sector (18 deg) away.
  for (size_t frame = 0; frame < 20; ++frame) {
    double angle = 0.6 * frame;
    if (frame == 5 || frame == 12) angle += 54.0;
    if (frame == 9) angle -= 18.0;
    anchors.push_back(RingAnchor(frame, angle));
  }
  // The pass end, 500 frames later, back at the start: its own group, smaller
  // than the first one but never compared with it.
  for (size_t frame = 520; frame < 526; ++frame) anchors.push_back(RingAnchor(frame, 2.0));
  // A lone anchor with no neighbour in time.
  anchors.push_back(RingAnchor(300, 180.0));

  const std::vector<bool> keep = FindConsistentAnchors(anchors, options);
  ASSERT_EQ(keep.size(), anchors.size());
  for (size_t i = 0; i < anchors.size(); ++i) {
    const size_t frame = anchors[i].frame_index;
    EXPECT_EQ(keep[i], !(frame == 5 || frame == 9 || frame == 12)) << "frame " << frame;
  }
}

TEST(FindConsistentAnchors, OrderOfTheListDoesNotMatter) {
  const AnchorConsistencyOptions options;
  std::vector<AnchorPose> anchors;
  for (size_t frame : {7, 3, 0, 5, 1, 6, 2, 4}) {
    anchors.push_back(RingAnchor(frame, 0.5 * frame + (frame == 2 ? 36.0 : 0.0)));
  }
  const std::vector<bool> keep = FindConsistentAnchors(anchors, options);
  for (size_t i = 0; i < anchors.size(); ++i) {
    EXPECT_EQ(keep[i], anchors[i].frame_index != 2) << "frame " << anchors[i].frame_index;
  }
}

TEST(FindConsistentAnchors, TwoWeakPosesAtACopyDoNotOutvoteAStrongTrueOne) {
  // As on a test preset built in CI: query frames 0 and 1 placed one sector
  // (18 deg) off with 95 and 75 inliers, frame 2 right with 228.
  std::vector<AnchorPose> anchors = {RingAnchor(0, 18.0), RingAnchor(1, 18.6), RingAnchor(2, 1.2)};
  anchors[0].num_inliers = 95;
  anchors[1].num_inliers = 75;
  anchors[2].num_inliers = 228;
  EXPECT_EQ(FindConsistentAnchors(anchors, AnchorConsistencyOptions()),
            (std::vector<bool>{false, false, true}));
  // With the lone one weaker (170 against 100), the two agreeing ones win;
  // within the ratio (170 against 150) nothing is rejected.
  anchors[2].num_inliers = 100;
  EXPECT_EQ(FindConsistentAnchors(anchors, AnchorConsistencyOptions()),
            (std::vector<bool>{true, true, false}));
  anchors[2].num_inliers = 150;
  EXPECT_EQ(FindConsistentAnchors(anchors, AnchorConsistencyOptions()),
            (std::vector<bool>{true, true, true}));
}

TEST(FindConsistentAnchors, AnchorsApartByMotionAloneBothStay) {
  // Frames 10 and 20 of a fast pass, 18 degrees apart by the motion itself:
  // two groups of one with about the same support (241 and 240 inliers), so
  // neither outweighs the other by min_support_ratio (1.2).
  std::vector<AnchorPose> anchors = {RingAnchor(10, 0.0), RingAnchor(20, 18.0)};
  anchors[0].num_inliers = 241;
  anchors[1].num_inliers = 240;
  EXPECT_EQ(FindConsistentAnchors(anchors, AnchorConsistencyOptions()),
            (std::vector<bool>{true, true}));
  anchors[0].num_inliers = 300;  // 1.25x: now the weaker one goes
  EXPECT_EQ(FindConsistentAnchors(anchors, AnchorConsistencyOptions()),
            (std::vector<bool>{true, false}));
}

TEST(FindConsistentAnchors, ChecksOptions) {
  AnchorConsistencyOptions options;
  EXPECT_TRUE(options.Check());
  options.max_frame_gap = 0;
  EXPECT_FALSE(options.Check());
  options = AnchorConsistencyOptions();
  options.max_rotation_deg = 0.0;
  EXPECT_FALSE(options.Check());
  options = AnchorConsistencyOptions();
  options.min_support_ratio = 0.9;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace anchorloc
