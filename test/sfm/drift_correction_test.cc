// SpreadDriftCorrection on a straight track: a drift that grows along the
// path is undone exactly; a drift that turns the track is mostly undone; the
// start, the frozen points and the images outside the segment stay.
#include "sfm/drift_correction.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "util/error.h"

namespace anchorloc {
namespace {

constexpr int kNumSegment = 5;  // images 2 to 6; image 1 is the start, frame 7 re-acquired

Rigid3d PoseAt(const Eigen::Vector3d& center, const Eigen::Quaterniond& rotation) {
  return Rigid3d(rotation, -(rotation * center));
}

// Images 1 (the start) to 6 at `cam_from_world`, each with 4 keypoints.
Reconstruction MakeTrack(const std::vector<Rigid3d>& cam_from_world) {
  Reconstruction model;
  model.AddCamera(Camera::Create(1, CameraModelId::kSimplePinhole, 100, 64, 48));
  for (size_t i = 0; i < cam_from_world.size(); ++i) {
    Image image;
    image.image_id = static_cast<image_t>(i + 1);
    image.name = "frame" + std::to_string(i + 1);
    image.camera_id = 1;
    image.cam_from_world = cam_from_world[i];
    image.points2D.resize(4);
    model.AddImage(image);
  }
  return model;
}

std::vector<image_t> Segment() {
  std::vector<image_t> segment;
  for (image_t id = 2; id < 2 + kNumSegment; ++id) segment.push_back(id);
  return segment;
}

TEST(SpreadDriftCorrection, AShortfallAlongThePathIsUndoneExactly) {
  // True centres 1 apart along x; the track ran 10% short, so frame k (k = 0
  // for the start, 6 for the re-acquired frame) drifted back by 0.1 k, which
  // is k / 6 of the 0.6 the re-acquired frame shows.
  const Eigen::Quaterniond rotation(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  std::vector<Rigid3d> truth, drifted;
  for (int k = 0; k <= kNumSegment; ++k) {
    truth.push_back(PoseAt(Eigen::Vector3d(k, 0, 0), rotation));
    drifted.push_back(PoseAt(Eigen::Vector3d(0.9 * k, 0, 0), rotation));
  }
  Reconstruction model = MakeTrack(drifted);
  // A frozen point; a point of frames 2 and 3 (shares 1/6 and 2/6); one of
  // the start and frame 3 (shares 0 and 2/6); one of frame 6 alone.
  const Eigen::Vector3d frozen_xyz(0, 0, 10);
  const point3D_t frozen = model.AddPoint3D(frozen_xyz, {{2, 0}, {3, 0}});
  const Eigen::Vector3d true_a(1, 1, 10), true_b(2, -1, 12), true_c(5, 0, 9);
  const Eigen::Vector3d shortfall(-0.6, 0, 0);
  const point3D_t a = model.AddPoint3D(true_a + 1.5 / 6 * shortfall, {{2, 1}, {3, 1}});
  const point3D_t b = model.AddPoint3D(true_b + 1.0 / 6 * shortfall, {{1, 2}, {3, 2}});
  const point3D_t c = model.AddPoint3D(true_c + 5.0 / 6 * shortfall, {{6, 3}});
  const Rigid3d tracked = PoseAt(Eigen::Vector3d(0.9 * 6, 0, 0), rotation);
  const Rigid3d reacquired = PoseAt(Eigen::Vector3d(6, 0, 0), rotation);

  const DriftCorrection result =
      SpreadDriftCorrection(1, Segment(), tracked, reacquired, frozen, &model);
  EXPECT_EQ(result.num_images, static_cast<size_t>(kNumSegment));
  EXPECT_EQ(result.num_points, 3u);  // not the frozen one
  EXPECT_NEAR(result.shift, 0.6, 1e-12);
  EXPECT_NEAR(result.rotation_deg, 0.0, 1e-9);
  for (int k = 0; k <= kNumSegment; ++k) {
    const Rigid3d& pose = model.GetImage(static_cast<image_t>(k + 1)).cam_from_world;
    EXPECT_LT((ProjectionCenter(pose) - ProjectionCenter(truth[k])).norm(), 1e-9) << k;
    EXPECT_LT(pose.rotation.angularDistance(truth[k].rotation), 1e-9) << k;
  }
  EXPECT_EQ(model.GetPoint3D(frozen).xyz, frozen_xyz);
  EXPECT_LT((model.GetPoint3D(a).xyz - true_a).norm(), 1e-9);
  EXPECT_LT((model.GetPoint3D(b).xyz - true_b).norm(), 1e-9);
  EXPECT_LT((model.GetPoint3D(c).xyz - true_c).norm(), 1e-9);
}

TEST(SpreadDriftCorrection, ATurnedTrackIsMostlyUndone) {
  // The track turned away by 1 degree a frame about the start: centre
  // errors 0.017 to 0.44 along the segment (0.0175 k^2), rotation errors 1 to
  // 5 degrees. The correction turns about the re-acquired frame's tracked
  // centre and shifts in proportion to the path, so it cannot undo this drift
  // exactly: every centre ends within 0.01 (0.0082 at most, seen) and every
  // rotation within 1e-4 rad (7.2e-5).
  const Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  std::vector<Rigid3d> truth, drifted;
  for (int k = 0; k <= kNumSegment + 1; ++k) {
    const Rigid3d true_pose = PoseAt(Eigen::Vector3d(k, 0, 0), rotation);
    const Eigen::Quaterniond turn(Eigen::AngleAxisd(k * M_PI / 180.0, Eigen::Vector3d::UnitY()));
    // drifted_from_world turns about the start's centre (the origin).
    const Rigid3d drifted_from_world(turn, Eigen::Vector3d::Zero());
    truth.push_back(true_pose);
    drifted.push_back(true_pose * drifted_from_world);
  }
  const Rigid3d tracked = drifted.back();
  const Rigid3d reacquired = truth.back();
  truth.pop_back();
  drifted.pop_back();
  Reconstruction model = MakeTrack(drifted);
  SpreadDriftCorrection(1, Segment(), tracked, reacquired, 0, &model);
  EXPECT_EQ(model.GetImage(1).cam_from_world.translation, drifted[0].translation);
  for (int k = 1; k <= kNumSegment; ++k) {
    const Rigid3d& pose = model.GetImage(static_cast<image_t>(k + 1)).cam_from_world;
    const double before = (ProjectionCenter(drifted[k]) - ProjectionCenter(truth[k])).norm();
    const double after = (ProjectionCenter(pose) - ProjectionCenter(truth[k])).norm();
    EXPECT_LT(after, 0.01) << k << ": " << before << " -> " << after;
    if (k == kNumSegment) EXPECT_GT(before, 0.4);
    EXPECT_LT(pose.rotation.angularDistance(truth[k].rotation), 1e-4) << k;
  }
}

TEST(SpreadDriftCorrection, PartialCorrectionMovesThePivotByItsShare) {
  const Rigid3d full(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized())),
      Eigen::Vector3d(0.5, -1, 2));
  const Eigen::Vector3d pivot(3, 1, -2);
  const Eigen::Vector3d x(-1, 4, 7);
  EXPECT_LT((PartialCorrection(full, pivot, 0.0) * x - x).norm(), 1e-12);
  EXPECT_LT((PartialCorrection(full, pivot, 1.0) * x - full * x).norm(), 1e-12);
  const Rigid3d third = PartialCorrection(full, pivot, 1.0 / 3);
  EXPECT_LT((third * pivot - (pivot + (full * pivot - pivot) / 3)).norm(), 1e-12);
  EXPECT_NEAR(third.rotation.angularDistance(Eigen::Quaterniond::Identity()), 0.4 / 3, 1e-12);
}

TEST(SpreadDriftCorrection, AnImageNotInTheModelIsAnError) {
  Reconstruction model = MakeTrack({Rigid3d(), Rigid3d()});
  EXPECT_THROW(SpreadDriftCorrection(1, {2, 9}, Rigid3d(), Rigid3d(), 0, &model), Error);
  EXPECT_THROW(SpreadDriftCorrection(8, {2}, Rigid3d(), Rigid3d(), 0, &model), Error);
}

}  // namespace
}  // namespace anchorloc
