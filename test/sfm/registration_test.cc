// Anchor and sequential registration on the synthetic ring (test/sfm/
// ring_scene.h): accuracy against the truth, the reference left bit-identical,
// anchors against tracking, live registration, checkpoints and resume. Where
// tracking breaks (copies, retries, relocalisation, bridging):
// registration_recovery_test.cc.
#include <algorithm>
#include <fstream>
#include <iostream>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "sfm/anchor_registration.h"
#include "sfm/motion_model.h"
#include "sfm/registration_bundle.h"
#include "sfm/registration_checkpoint.h"
#include "sfm/registration_common.h"
#include "sfm/ring_registration_checks.h"
#include "sfm/ring_scene.h"
#include "sfm/sequential_registration.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {

using test::Errors;
using test::ExpectReferenceBitIdentical;
using test::PositionErrors;

class RingRegistration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new test::RingScene(test::MakeRingScene());
    dir_ = new test::TempDir("ring_registration");
    test::WriteRingDatabase(*scene_, *dir_ / "database.db");
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete scene_;
  }
  // Registers anchors at the given query indices (location knowledge: the
  // two true nearest reference images).
  static Reconstruction WithAnchors(
      const Database& database, const std::vector<int>& indices,
      AnchorRegistrationSummary* summary = nullptr, const Reconstruction* reference = nullptr,
      const AnchorRegistrationOptions& options = AnchorRegistrationOptions()) {
    Reconstruction model = reference != nullptr ? *reference : scene_->reference;
    std::vector<AnchorSpec> anchors;
    for (const int i : indices) {
      AnchorSpec spec;
      spec.name = scene_->query_names[i];
      for (const image_t id :
           test::NearestReferenceImages(*scene_, scene_->truth.at(spec.name), 2)) {
        spec.reference_names.push_back(scene_->reference.GetImage(id).name);
      }
      anchors.push_back(spec);
    }
    const AnchorRegistrationSummary result = RegisterAnchors(database, anchors, options, &model);
    if (summary != nullptr) *summary = result;
    return model;
  }
  static test::RingScene* scene_;
  static test::TempDir* dir_;
};

test::RingScene* RingRegistration::scene_ = nullptr;
test::TempDir* RingRegistration::dir_ = nullptr;

TEST_F(RingRegistration, AnchorsRegisterAccuratelyAndLeaveTheReferenceUnchanged) {
  const Database database = Database::Open(*dir_ / "database.db");
  AnchorRegistrationSummary summary;
  const Reconstruction model = WithAnchors(database, {10, 60}, &summary);
  ASSERT_EQ(summary.num_registered, 2u);
  EXPECT_GT(summary.num_new_points, 0u);
  const Errors errors =
      PositionErrors(*scene_, model, {scene_->query_names[10], scene_->query_names[60]});
  EXPECT_EQ(errors.num_registered, 2u);
  EXPECT_LT(errors.max, 0.1);  // mm; keypoint noise 0.3 px at 50 mm depth
  ExpectReferenceBitIdentical(scene_->reference, model);
  model.CheckConsistency("anchored model");
}

// Sequential registration takes the points up to the largest id no frame
// sees for the reference's. A new point whose anchor observation the anchor
// adjustment filtered must not survive on reference images alone.
TEST_F(RingRegistration, EveryPointAnchorRegistrationAddsHasAnAnchorInItsTrack) {
  const Database database = Database::Open(*dir_ / "database.db");
  AnchorRegistrationOptions options;
  options.bundle.max_reproj_error_px = 0.3;  // px: the keypoint noise, so many are filtered
  AnchorRegistrationSummary summary;
  const Reconstruction model = WithAnchors(database, {10, 60}, &summary, nullptr, options);
  ASSERT_EQ(summary.num_registered, 2u);
  EXPECT_GT(summary.bundle.num_filtered_observations, 50u);
  EXPECT_GT(summary.num_new_points, 0u);
  const std::set<image_t> anchors = {model.FindImageWithName(scene_->query_names[10])->image_id,
                                     model.FindImageWithName(scene_->query_names[60])->image_id};
  size_t num_new = 0;
  for (const point3D_t id : model.Point3DIds()) {
    if (scene_->reference.ExistsPoint3D(id)) continue;
    ++num_new;
    const std::vector<TrackElement>& track = model.GetPoint3D(id).track;
    EXPECT_TRUE(std::any_of(track.begin(), track.end(),
                            [&](const TrackElement& e) { return anchors.count(e.image_id) > 0; }))
        << "point " << id;
  }
  EXPECT_EQ(num_new, summary.num_new_points);
  ExpectReferenceBitIdentical(scene_->reference, model);
  model.CheckConsistency("anchored model");
}

TEST_F(RingRegistration, AnchorListErrorsNameTheImage) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = scene_->reference;
  AnchorSpec unknown{"query/missing.png", {}};
  EXPECT_THROW(RegisterAnchors(database, {unknown}, AnchorRegistrationOptions(), &model), Error);
  AnchorSpec reference{scene_->reference.GetImage(1).name, {}};
  EXPECT_THROW(RegisterAnchors(database, {reference}, AnchorRegistrationOptions(), &model), Error);
}

// Listed reference images the model lacks are skipped; an anchor left with
// none fails, saying so, and the others still register.
TEST_F(RingRegistration, ListedImagesTheModelLacksAreSkipped) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = scene_->reference;
  AnchorSpec partly{scene_->query_names[10], {"db9/none.png"}};
  for (const image_t id : test::NearestReferenceImages(*scene_, scene_->truth.at(partly.name), 2)) {
    partly.reference_names.push_back(scene_->reference.GetImage(id).name);
  }
  const AnchorSpec none_left{scene_->query_names[60], {"db9/none.png", "db9/gone.png"}};
  const AnchorRegistrationSummary summary =
      RegisterAnchors(database, {partly, none_left}, AnchorRegistrationOptions(), &model);
  ASSERT_EQ(summary.anchors.size(), 2u);
  EXPECT_TRUE(summary.anchors[0].registered) << summary.anchors[0].failure;
  EXPECT_EQ(summary.anchors[0].num_candidates, 2u);
  EXPECT_FALSE(summary.anchors[1].registered);
  EXPECT_EQ(summary.anchors[1].failure,
            "none of its 2 listed reference images is in the reference model");
  EXPECT_LT(PositionErrors(*scene_, model, {partly.name}).max, 0.1);  // mm, as above
}

// The place list fills the anchors that list no image, skips the names the
// model lacks, and refuses a list of which the model holds none.
TEST_F(RingRegistration, PlaceImagesAreMatchedWithAnchorsThatListNone) {
  const Database database = Database::Open(*dir_ / "database.db");
  const std::string anchor = scene_->query_names[10];
  std::vector<std::string> place;
  for (const image_t id : test::NearestReferenceImages(*scene_, scene_->truth.at(anchor), 3)) {
    place.push_back(scene_->reference.GetImage(id).name);
  }
  place.push_back("db9/none.png");
  const std::vector<std::string> own{scene_->reference.GetImage(1).name};
  std::vector<AnchorSpec> anchors{{anchor, {}}, {scene_->query_names[60], own}};
  const std::vector<std::string> missing = ListPlaceImages(scene_->reference, place, &anchors);
  EXPECT_EQ(missing, std::vector<std::string>{"db9/none.png"});
  EXPECT_EQ(anchors[0].reference_names, std::vector<std::string>(place.begin(), place.end() - 1));
  EXPECT_EQ(anchors[1].reference_names, own);
  EXPECT_THROW(ListPlaceImages(scene_->reference, {"db9/none.png"}, &anchors), Error);
  EXPECT_THROW(ListPlaceImages(scene_->reference, {}, &anchors), Error);

  Reconstruction model = scene_->reference;
  const AnchorRegistrationSummary summary =
      RegisterAnchors(database, {anchors[0]}, AnchorRegistrationOptions(), &model);
  ASSERT_EQ(summary.num_registered, 1u);
  EXPECT_EQ(summary.anchors[0].num_candidates, 3u);
  EXPECT_LT(PositionErrors(*scene_, model, {anchor}).max, 0.1);  // mm, as above
}

TEST_F(RingRegistration, SequentialRegistersForwardBackwardAndChecksDrift) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = WithAnchors(database, {10, 60});
  const Reconstruction anchored = model;
  const SequentialRegistrationSummary summary =
      RegisterSequence(database, scene_->query_names, SequentialRegistrationOptions(), &model);
  const Errors errors = PositionErrors(*scene_, model, scene_->query_names);
  const size_t num_frames = scene_->query_names.size();
  EXPECT_GE(errors.num_registered, num_frames * 95 / 100);
  EXPECT_EQ(summary.num_registered, errors.num_registered);
  EXPECT_LT(errors.median, 0.2);  // mm
  EXPECT_LT(errors.max, 1.0);     // no frame at a repeated copy (18 deg = 62 mm away)
  ExpectReferenceBitIdentical(scene_->reference, model);
  model.CheckConsistency("registered model");
  ASSERT_EQ(summary.frames.size(), num_frames);
  size_t num_backward = 0;
  for (size_t i = 0; i < num_frames; ++i) {
    const FrameRecord& record = summary.frames[i];
    EXPECT_EQ(record.name, scene_->query_names[i]);
    if (record.method == RegistrationMethod::kBackward) ++num_backward;
    if (i < 10 && record.registered) {
      EXPECT_TRUE(record.method == RegistrationMethod::kBackward ||
                  record.method == RegistrationMethod::kRetry);
    }
  }
  EXPECT_GE(num_backward, 9u);
  EXPECT_EQ(summary.frames[10].method, RegistrationMethod::kAnchor);
  EXPECT_EQ(summary.frames[10].anchor_check, AnchorCheck::kNotChecked);  // the earliest
  ASSERT_TRUE(summary.frames[60].anchor_jump.has_value());
  EXPECT_LT(*summary.frames[60].anchor_jump, 0.5);  // mm of drift over 50 frames
  EXPECT_EQ(summary.frames[60].anchor_check, AnchorCheck::kAgreed);
  EXPECT_GT(summary.num_new_points, 0u);
  // Every frame sees at least 50 reference points of the ring: the
  // reference holds each pose, so no windowed adjustment has a pose to free.
  EXPECT_EQ(summary.num_local_bundle_adjustments, 0u);

  // Unless the windowed adjustments refine the held poses too: one every 10
  // frames of each pass, and the frames as accurate.
  SequentialRegistrationOptions windowed;
  windowed.local_ba_refines_held_poses = true;
  Reconstruction adjusted = anchored;
  const SequentialRegistrationSummary adjusted_summary =
      RegisterSequence(database, scene_->query_names, windowed, &adjusted);
  EXPECT_GE(adjusted_summary.num_local_bundle_adjustments, (num_frames - 1) / 10);
  const Errors adjusted_errors = PositionErrors(*scene_, adjusted, scene_->query_names);
  EXPECT_EQ(adjusted_errors.num_registered, errors.num_registered);
  EXPECT_LT(adjusted_errors.median, 0.2);  // mm
  EXPECT_LT(adjusted_errors.max, 1.0);
  ExpectReferenceBitIdentical(scene_->reference, adjusted);
}

// Frames arriving one at a time: the anchor at frame 10 arrives with the
// frames before it, which are registered backward at once; every later frame
// is registered when added, as accurately as RegisterSequence registers it,
// and a later anchor (frame 60) is checked against tracking.
TEST_F(RingRegistration, LiveRegistrationRegistersEachFrameAsItArrives) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = WithAnchors(database, {10});
  const std::vector<std::string>& names = scene_->query_names;
  LiveSequenceRegistration live(database, {names.begin(), names.begin() + 11},
                                SequentialRegistrationOptions(), &model);
  EXPECT_THROW(live.Add(names[11]), Error);  // before Start
  live.Start();
  std::vector<size_t> newly = live.TakeNewlyRegistered();
  EXPECT_GE(newly.size(), 10u) << "the anchor and the frames before it";
  EXPECT_TRUE(live.TakeNewlyRegistered().empty());
  size_t num_at_arrival = 0;
  for (size_t i = 11; i < names.size(); ++i) {
    if (i == 60) {
      // A later anchor, registered into the model before it is added: the
      // pass checks it against tracking.
      AnchorSpec spec;
      spec.name = names[i];
      for (const image_t id :
           test::NearestReferenceImages(*scene_, scene_->truth.at(names[i]), 2)) {
        spec.reference_names.push_back(scene_->reference.GetImage(id).name);
      }
      ASSERT_EQ(
          RegisterAnchors(database, {spec}, AnchorRegistrationOptions(), &model).num_registered,
          1u);
    }
    live.Add(names[i]);
    newly = live.TakeNewlyRegistered();
    num_at_arrival += std::count(newly.begin(), newly.end(), i);
    for (const size_t k : newly) {
      EXPECT_LE(k, i);
      const Rigid3d& truth = scene_->truth.at(names[k]);
      EXPECT_LT(CenterDistance(live.CamFromWorld(k), truth), 1.0) << names[k];  // mm
    }
  }
  EXPECT_GE(num_at_arrival, (names.size() - 11) * 95 / 100);
  EXPECT_THROW(live.Add(names[5]), Error);  // added before
  EXPECT_THROW(live.Add(scene_->reference.GetImage(scene_->reference_ids[0]).name), Error);
  EXPECT_THROW(live.Add("no_such_frame.png"), Error);
  const SequentialRegistrationSummary summary = live.Finish();
  const Errors errors = PositionErrors(*scene_, model, names);
  EXPECT_GE(errors.num_registered, names.size() * 95 / 100);
  EXPECT_EQ(summary.num_registered, errors.num_registered);
  EXPECT_LT(errors.median, 0.2);  // mm, as RegisterSequence's
  EXPECT_LT(errors.max, 1.0);
  ExpectReferenceBitIdentical(scene_->reference, model);
  EXPECT_THROW(live.Add(names.back()), Error);  // after Finish
  EXPECT_EQ(summary.frames[60].method, RegistrationMethod::kAnchor);
  EXPECT_EQ(summary.frames[60].anchor_check, AnchorCheck::kAgreed);
}

// With min_num_reference_inliers 0 every frame is adjusted as the paper
// does (every 10 frames, the last 10): the schedule runs, and the frames end
// within the same bounds as when the reference holds them.
TEST_F(RingRegistration, WithoutReferenceHoldWindowedAdjustmentsRun) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = WithAnchors(database, {10, 60});
  SequentialRegistrationOptions options;
  options.min_num_reference_inliers = 0;
  const SequentialRegistrationSummary summary =
      RegisterSequence(database, scene_->query_names, options, &model);
  const Errors errors = PositionErrors(*scene_, model, scene_->query_names);
  EXPECT_GE(errors.num_registered, scene_->query_names.size() * 95 / 100);
  EXPECT_LT(errors.median, 0.2);  // mm
  EXPECT_LT(errors.max, 1.0);     // mm
  EXPECT_GE(summary.num_local_bundle_adjustments, errors.num_registered / 10 - 1);
  ExpectReferenceBitIdentical(scene_->reference, model);
}

// New points (above max_id) with an observation in a reference image.
size_t NumNewPointsSeenByTheReference(const Reconstruction& model, point3D_t max_id,
                                      const Reconstruction& reference) {
  size_t count = 0;
  for (const point3D_t id : model.Point3DIds()) {
    if (id <= max_id) continue;
    const std::vector<TrackElement>& track = model.GetPoint3D(id).track;
    count += std::any_of(track.begin(), track.end(),
                         [&](const TrackElement& e) { return reference.ExistsImage(e.image_id); })
                 ? 1
                 : 0;
  }
  return count;
}

// A reference with exact poses and points off by about a pixel, as colmap's
// point_triangulator makes from surveyed poses: the frames the reference
// holds inherit the points' errors. The points the frames triangulate with
// their reference views, whose poses are exact, let the final adjustment
// take much of it out.
TEST_F(RingRegistration, PointsWithTheReferenceViewsLetTheFinalAdjustmentRefineHeldPoses) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction reference = scene_->reference;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.2);  // mm: about 1 px at the wall
  for (const point3D_t id : reference.Point3DIds()) {
    reference.GetPoint3D(id).xyz += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  const Reconstruction anchored = WithAnchors(database, {10, 60}, nullptr, &reference);
  point3D_t max_anchored = 0;
  for (const point3D_t id : anchored.Point3DIds()) max_anchored = std::max(max_anchored, id);

  SequentialRegistrationOptions paper;
  paper.triangulate_with_reference = false;
  paper.final_ba_refines_held_poses = false;
  Reconstruction held = anchored;
  RegisterSequence(database, scene_->query_names, paper, &held);
  Reconstruction refined = anchored;
  RegisterSequence(database, scene_->query_names, SequentialRegistrationOptions(), &refined);

  EXPECT_EQ(NumNewPointsSeenByTheReference(held, max_anchored, reference), 0u);
  EXPECT_GT(NumNewPointsSeenByTheReference(refined, max_anchored, reference), 100u);
  const Errors held_errors = PositionErrors(*scene_, held, scene_->query_names);
  const Errors refined_errors = PositionErrors(*scene_, refined, scene_->query_names);
  std::cout << "median position error: held " << held_errors.median << " mm, refined "
            << refined_errors.median << " mm\n";
  EXPECT_EQ(refined_errors.num_registered, held_errors.num_registered);
  EXPECT_LT(refined_errors.median, 0.8 * held_errors.median);  // 0.114 against 0.170 mm at seed 11
  ExpectReferenceBitIdentical(reference, refined);
  refined.CheckConsistency("refined model");

  // With the reference's points free as well (its poses constant), as
  // colmap's mapper with fixed existing images: the points move towards the
  // truth, and the frames with them.
  SequentialRegistrationOptions free_points;
  free_points.final_ba_refines_reference_points = true;
  Reconstruction moved = anchored;
  RegisterSequence(database, scene_->query_names, free_points, &moved);
  const Errors moved_errors = PositionErrors(*scene_, moved, scene_->query_names);
  std::cout << "with the reference's points free: " << moved_errors.median << " mm\n";
  EXPECT_EQ(moved_errors.num_registered, held_errors.num_registered);
  EXPECT_LT(moved_errors.median, refined_errors.median);
  double error_before = 0.0;
  double error_after = 0.0;
  for (const point3D_t id : reference.Point3DIds()) {
    const Eigen::Vector3d& truth = scene_->reference.GetPoint3D(id).xyz;
    error_before += (reference.GetPoint3D(id).xyz - truth).norm();
    error_after += (moved.GetPoint3D(id).xyz - truth).norm();
  }
  EXPECT_LT(error_after, 0.9 * error_before);  // summed over the reference's points
  for (const image_t id : reference.ImageIds()) {
    EXPECT_TRUE(reference.GetImage(id).cam_from_world.translation ==
                moved.GetImage(id).cam_from_world.translation);
  }
  moved.CheckConsistency("model with the reference's points moved");
}

// The anchor's pose turned 18 deg about the ring axis (47 mm away): one
// repeated copy off, as anchor_register does when a repeated part outvotes
// the truth.
void MisplaceAnchor(const std::string& name, Reconstruction* model) {
  const Rigid3d turn(
      Eigen::Quaterniond(Eigen::AngleAxisd(18.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d::Zero());
  Image& anchor = model->GetImage(model->FindImageWithName(name)->image_id);
  anchor.cam_from_world = anchor.cam_from_world * turn;
}

TEST_F(RingRegistration, AnchorAtARepeatedPartGivesWayToConfirmedTracking) {
  const Database database = Database::Open(*dir_ / "database.db");
  // Anchor 20 agrees with the tracking from anchor 10, so tracking that
  // reaches the misplaced anchor 60 is confirmed.
  Reconstruction model = WithAnchors(database, {10, 20, 60});
  MisplaceAnchor(scene_->query_names[60], &model);
  ASSERT_GT(CenterDistance(model.FindImageWithName(scene_->query_names[60])->cam_from_world,
                           scene_->truth.at(scene_->query_names[60])),
            40.0);
  const SequentialRegistrationSummary summary =
      RegisterSequence(database, scene_->query_names, SequentialRegistrationOptions(), &model);
  EXPECT_EQ(summary.frames[20].anchor_check, AnchorCheck::kAgreed);
  const FrameRecord& record = summary.frames[60];
  ASSERT_TRUE(record.anchor_jump_deg.has_value());
  EXPECT_NEAR(*record.anchor_jump_deg, 18.0, 0.5);  // the plant, less drift
  EXPECT_EQ(record.anchor_check, AnchorCheck::kYielded);
  EXPECT_EQ(record.method, RegistrationMethod::kForward);  // its pose is tracking's now
  const Errors errors = PositionErrors(*scene_, model, scene_->query_names);
  EXPECT_GE(errors.num_registered, scene_->query_names.size() * 95 / 100);
  EXPECT_LT(errors.max, 1.0);  // mm: frame 60 and every frame after it at the truth
  ExpectReferenceBitIdentical(scene_->reference, model);
  model.CheckConsistency("registered model");

  // Switched off, the misplaced anchor stays and takes the frames after it along.
  Reconstruction kept = WithAnchors(database, {10, 20, 60});
  MisplaceAnchor(scene_->query_names[60], &kept);
  SequentialRegistrationOptions options;
  options.anchors_yield_to_tracking = false;
  const SequentialRegistrationSummary off =
      RegisterSequence(database, scene_->query_names, options, &kept);
  EXPECT_EQ(off.frames[60].anchor_check, AnchorCheck::kKept);
  EXPECT_GT(PositionErrors(*scene_, kept, {scene_->query_names[61]}).max, 10.0);
}

TEST_F(RingRegistration, MisplacedEarliestAnchorIsDroppedNotFollowed) {
  const Database database = Database::Open(*dir_ / "database.db");
  // Tracking from the misplaced anchor 10 is unconfirmed, so anchor 20,
  // which disagrees with it, is kept; frames 10 to 19 are registered again
  // backwards from 20 (10 as a plain frame), the backward pass goes on from
  // there, and anchor 60 agrees with the tracking from 20.
  Reconstruction model = WithAnchors(database, {10, 20, 60});
  MisplaceAnchor(scene_->query_names[10], &model);
  const SequentialRegistrationSummary summary =
      RegisterSequence(database, scene_->query_names, SequentialRegistrationOptions(), &model);
  EXPECT_EQ(summary.frames[10].anchor_check, AnchorCheck::kDropped);
  EXPECT_EQ(summary.frames[10].method, RegistrationMethod::kBackward);
  EXPECT_EQ(summary.frames[20].anchor_check, AnchorCheck::kKept);
  EXPECT_EQ(summary.frames[20].method, RegistrationMethod::kAnchor);
  EXPECT_EQ(summary.frames[60].anchor_check, AnchorCheck::kAgreed);
  const Errors errors = PositionErrors(*scene_, model, scene_->query_names);
  EXPECT_GE(errors.num_registered, scene_->query_names.size() * 95 / 100);
  EXPECT_EQ(summary.num_registered, errors.num_registered);
  EXPECT_LT(errors.max, 1.0);  // mm: every frame at the truth, frame 10 too
  ExpectReferenceBitIdentical(scene_->reference, model);
  model.CheckConsistency("registered model");

  // Switched off, the misplaced anchor stays and takes frames 11 to 19 along.
  Reconstruction kept = WithAnchors(database, {10, 20, 60});
  MisplaceAnchor(scene_->query_names[10], &kept);
  SequentialRegistrationOptions options;
  options.anchors_yield_to_tracking = false;
  RegisterSequence(database, scene_->query_names, options, &kept);
  EXPECT_GT(PositionErrors(*scene_, kept, {scene_->query_names[11]}).max, 10.0);
}

// Moves the anchor `name` and the points only it and the reference see (the
// ones anchor_register triangulated) by `shift` in world coordinates: an
// anchor that is off together with its points, so they agree with each other.
void ShiftAnchorWithItsPoints(const std::string& name, const Eigen::Vector3d& shift,
                              const Reconstruction& reference, Reconstruction* model) {
  Image& anchor = model->GetImage(model->FindImageWithName(name)->image_id);
  anchor.cam_from_world.translation -= anchor.cam_from_world.rotation * shift;
  for (const Point2D& point2D : anchor.points2D) {
    if (point2D.HasPoint3D() && !reference.ExistsPoint3D(point2D.point3D_id)) {
      model->GetPoint3D(point2D.point3D_id).xyz += shift;
    }
  }
}

// A frame after such an anchor sees the anchor's points and the reference's.
// RANSAC over all of them follows the anchor, and the reference's inliers
// under that pose are only those a wrong pose still explains; refined on
// them, the held pose stays near the anchor's. RANSAC on the reference's
// correspondences near that pose (the sparse reference's copies of the part,
// 18 deg away, lie outside the gate) does not. The anchor itself comes back
// in the final adjustment once its points are free there.
TEST_F(RingRegistration, FramesHeldByTheReferenceDoNotFollowAnAnchorThatIsOff) {
  const Database database = Database::Open(*dir_ / "database.db");
  // A sparse reference (1 point in 4 kept), so that the anchor's points
  // outnumber the reference's in the frames after it, as on a drive.
  Reconstruction reference = scene_->reference;
  for (const point3D_t id : scene_->reference.Point3DIds()) {
    if (id % 4 != 0) reference.DeletePoint3D(id);
  }
  const Eigen::Vector3d shift(0.0, 0.0, 2.0);  // mm: 10 px at the wall
  const std::string& anchor = scene_->query_names[10];
  const std::vector<std::string> after(scene_->query_names.begin() + 11,
                                       scene_->query_names.begin() + 16);
  Reconstruction anchored = WithAnchors(database, {10}, nullptr, &reference);
  ShiftAnchorWithItsPoints(anchor, shift, reference, &anchored);
  const auto run = [&](const SequentialRegistrationOptions& options, Errors* anchor_errors) {
    Reconstruction model = anchored;
    RegisterSequence(database, scene_->query_names, options, &model);
    ExpectReferenceBitIdentical(reference, model);
    *anchor_errors = PositionErrors(*scene_, model, {anchor});
    return PositionErrors(*scene_, model, after);
  };
  Errors anchor_errors;
  const Errors errors = run(SequentialRegistrationOptions(), &anchor_errors);
  EXPECT_EQ(errors.num_registered, after.size());
  EXPECT_LT(errors.max, 0.2);         // mm: 0.053 at this scene
  EXPECT_LT(anchor_errors.max, 0.2);  // mm: 0.030

  SequentialRegistrationOptions frozen;
  frozen.final_ba_refines_anchor_points = false;
  Errors frozen_anchor;
  const Errors frozen_errors = run(frozen, &frozen_anchor);
  EXPECT_LT(frozen_errors.max, 0.2);  // mm: the frames as before
  EXPECT_GT(frozen_anchor.max, 1.5);  // mm: the anchor held where it was put

  SequentialRegistrationOptions followed = frozen;
  followed.held_pose_from_reference_ransac = false;
  Errors followed_anchor;
  const Errors followed_errors = run(followed, &followed_anchor);
  std::cout << "frames 11 to 15, largest position error: " << errors.max << " mm (anchor "
            << anchor_errors.max << " mm); the anchor's points frozen: " << frozen_errors.max
            << " (" << frozen_anchor.max
            << "); without the reference's own RANSAC too: " << followed_errors.max << " ("
            << followed_anchor.max << ")\n";
  EXPECT_GT(followed_errors.max, 1.0);  // mm: 2.05, the anchor's 2 mm
}

TEST_F(RingRegistration, ResumedFromACheckpointEndsAsTheUninterruptedRun) {
  const Database database = Database::Open(*dir_ / "database.db");
  SequentialRegistrationOptions options;
  options.checkpoint_interval = 15;
  // Plain anchors; and a misplaced earliest one, dropped at frame 20 before
  // the checkpoint (the third, about 45 frames in).
  for (const bool misplaced : {false, true}) {
    SCOPED_TRACE(misplaced ? "earliest anchor misplaced" : "anchors right");
    Reconstruction anchored = WithAnchors(database, {10, 20, 60});
    if (misplaced) MisplaceAnchor(scene_->query_names[10], &anchored);
    // The third checkpoint is the one resumed from.
    const SequentialRegistrationSummary full = test::ExpectResumeEndsAsUninterrupted(
        database, *scene_, scene_->query_names, options, &anchored, 3, *dir_ / "checkpoint");
    EXPECT_EQ(full.frames[10].anchor_check,
              misplaced ? AnchorCheck::kDropped : AnchorCheck::kNotChecked);
    const RegistrationState state = ReadRegistrationState(*dir_ / "checkpoint" / "state.txt");
    EXPECT_EQ(state.stage, RegistrationState::Stage::kForward);
    EXPECT_GT(state.num_registered, 20u);
  }
  // A state for another frame list is refused.
  const RegistrationState state = ReadRegistrationState(*dir_ / "checkpoint" / "state.txt");
  SequentialRegistrationHooks resume;
  resume.resume = &state;
  std::vector<std::string> fewer(scene_->query_names.begin(), scene_->query_names.end() - 1);
  Reconstruction other;
  ReadCheckpoint(*dir_ / "checkpoint", &other);
  EXPECT_THROW(RegisterSequence(database, fewer, options, &other, {}, resume), Error);
}

TEST(RegistrationState, RoundTripsThroughTextAndRejectsCorruption) {
  test::TempDir dir("registration_state");
  RegistrationState state;
  state.stage = RegistrationState::Stage::kBackward;
  state.next_index = 7;
  state.max_input_point3D_id = 12345;
  state.max_reference_point3D_id = 12000;
  state.elapsed_s = 1.0 / 3.0;
  state.registration_order = {0};
  state.pending_retries = {0};
  FrameState frame;
  frame.anchor = true;
  frame.registered = true;
  frame.scene_depth = 0.1;
  frame.record.name = "query/000003.png";
  frame.record.image_id = 9;
  frame.record.method = RegistrationMethod::kAnchor;
  frame.record.anchor_jump = 2.0 / 3.0;
  frame.record.anchor_check = AnchorCheck::kKept;
  FrameState relocalised;
  relocalised.registered = true;
  relocalised.record.name = "query/000004.png";
  relocalised.held = true;
  relocalised.rival_ratio = 0.75;
  relocalised.rival_from_world = Rigid3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 0, 1))), {41.0, -2.0, 0.5});
  state.frames = {frame, relocalised};
  WriteRegistrationState(state, dir / "state.txt");
  const RegistrationState read = ReadRegistrationState(dir / "state.txt");
  EXPECT_EQ(read.stage, state.stage);
  EXPECT_EQ(read.next_index, 7);
  EXPECT_EQ(read.max_input_point3D_id, 12345u);
  EXPECT_EQ(read.max_reference_point3D_id, 12000u);
  EXPECT_EQ(read.elapsed_s, state.elapsed_s);  // 17 digits: exact
  EXPECT_EQ(read.registration_order, state.registration_order);
  ASSERT_EQ(read.frames.size(), 2u);
  EXPECT_EQ(read.frames[0].scene_depth, 0.1);
  EXPECT_EQ(read.frames[0].rival_ratio, 0.0);
  EXPECT_EQ(read.frames[1].rival_ratio, 0.75);
  EXPECT_FALSE(read.frames[0].held);
  EXPECT_TRUE(read.frames[1].held);
  EXPECT_TRUE(read.frames[1].rival_from_world.rotation.isApprox(
      relocalised.rival_from_world.rotation, 1e-15));
  EXPECT_EQ(read.frames[1].rival_from_world.translation, relocalised.rival_from_world.translation);
  EXPECT_EQ(read.frames[0].record.anchor_jump, state.frames[0].record.anchor_jump);
  EXPECT_FALSE(read.frames[0].record.anchor_jump_deg.has_value());
  EXPECT_EQ(read.frames[0].record.anchor_check, AnchorCheck::kKept);
  std::vector<std::string> lines = ReadLines(dir / "state.txt");
  lines[2] = "next_index seven";
  std::ofstream corrupt(dir / "corrupt.txt");
  for (const std::string& line : lines) corrupt << line << '\n';
  corrupt.close();
  try {
    ReadRegistrationState(dir / "corrupt.txt");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("corrupt.txt:3"), std::string::npos) << error.what();
  }
  // A list's count is checked against its values, and a huge one allocates
  // nothing (found by fuzzing: it was the size of a vector made up front).
  const auto list_error = [&](const std::string& registration_order) {
    std::vector<std::string> edited = ReadLines(dir / "state.txt");
    for (std::string& line : edited) {
      if (StringStartsWith(line, "registration_order ")) line = registration_order;
    }
    std::ofstream stream(dir / "list.txt");
    for (const std::string& line : edited) stream << line << '\n';
    stream.close();
    try {
      ReadRegistrationState(dir / "list.txt");
    } catch (const Error& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  EXPECT_NE(list_error("registration_order 999999999999999999 0")
                .find("list.txt:12: 'registration_order' has fewer than 999999999999999999 values"),
            std::string::npos);
  EXPECT_NE(list_error("registration_order 1 0 1").find("has more than 1 values"),
            std::string::npos);
  EXPECT_EQ(list_error("registration_order 2 1 0"), "");
  // A state an older build wrote is refused by name, not parsed.
  lines = ReadLines(dir / "state.txt");
  lines[0] = "# anchorloc sequential registration state v1";
  std::ofstream old(dir / "old.txt");
  for (const std::string& line : lines) old << line << '\n';
  old.close();
  try {
    ReadRegistrationState(dir / "old.txt");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what())
                  .find("old.txt:1: a registration state of another version "
                        "(v1; this build reads v5): run again without --resume"),
              std::string::npos)
        << error.what();
  }
}

// Anchors at query frames 10 to 13, moved off their registered poses so that
// an adjustment has work to do; their ids in `ids`.
Reconstruction PerturbedAnchors(const test::RingScene& scene, const Reconstruction& registered,
                                std::vector<image_t>* ids) {
  Reconstruction model = registered;
  for (const int i : {10, 11, 12, 13}) {
    Image& image = model.GetImage(scene.query_ids[i]);
    image.cam_from_world.translation += Eigen::Vector3d(0.3, -0.2, 0.1);
    ids->push_back(image.image_id);
  }
  return model;
}

TEST_F(RingRegistration, WindowedBundleAdjustmentKeepsTheReferenceBitIdentical) {
  const Database database = Database::Open(*dir_ / "database.db");
  std::vector<image_t> ids;
  Reconstruction model = PerturbedAnchors(*scene_, WithAnchors(database, {10, 11, 12, 13}), &ids);
  const point3D_t max_reference = MaxPoint3DId(scene_->reference);
  const RegistrationBundleSummary summary = AdjustRegisteredFrames(
      &model, ids, [&](point3D_t id) { return id <= max_reference; }, RegistrationBundleOptions());
  ASSERT_TRUE(summary.solve.IsUsable());
  EXPECT_GT(summary.solve.num_constant_points, 0u);
  EXPECT_EQ(summary.solve.num_variable_poses, 4u);
  ExpectReferenceBitIdentical(scene_->reference, model);
  const Errors errors = PositionErrors(*scene_, model, {scene_->query_names[10]});
  EXPECT_LT(errors.max, 0.1);  // mm: the perturbation is undone
}

TEST_F(RingRegistration, KeypointScalesWeighTheAdjustment) {
  // The adjustment above with the database's keypoints. The ring's database
  // stores no shapes (every keypoint at its image's median scale), which
  // gives the unweighted poses bit for bit. A copy in which every third
  // keypoint is 4 times the others' scale gives those observations a
  // weight of (0.7^2 + 1) / (0.7^2 + 16) = 0.09 and other poses, still within
  // 0.1 mm of the truth.
  const Database database = Database::Open(*dir_ / "database.db");
  std::vector<image_t> ids;
  const Reconstruction start =
      PerturbedAnchors(*scene_, WithAnchors(database, {10, 11, 12, 13}), &ids);
  const point3D_t max_reference = MaxPoint3DId(scene_->reference);
  auto adjust = [&](FeatureCache* features) {
    Reconstruction model = start;
    EXPECT_TRUE(AdjustRegisteredFrames(
                    &model, ids, [&](point3D_t id) { return id <= max_reference; },
                    RegistrationBundleOptions(), {}, features)
                    .solve.IsUsable());
    return model;
  };
  const Reconstruction unweighted = adjust(nullptr);
  FeatureCache without_shapes(&database, 64);
  const Reconstruction alike = adjust(&without_shapes);

  test::RingScene shaped = *scene_;
  for (auto& [image_id, keypoints] : shaped.keypoints) {
    keypoints.affine.setZero(keypoints.xy.rows(), 4);
    for (Eigen::Index i = 0; i < keypoints.xy.rows(); ++i) {
      const float scale = i % 3 == 0 ? 8.0f : 2.0f;
      keypoints.affine.row(i) << scale, 0.0f, 0.0f, scale;
    }
  }
  test::TempDir shaped_dir("ring_registration_shapes");
  test::WriteRingDatabase(shaped, shaped_dir / "database.db");
  const Database shaped_database = Database::Open(shaped_dir / "database.db");
  FeatureCache with_shapes(&shaped_database, 64);
  const Reconstruction weighted = adjust(&with_shapes);

  double largest_change = 0.0;
  for (const image_t id : ids) {
    const Rigid3d& a = unweighted.GetImage(id).cam_from_world;
    EXPECT_EQ(a.translation, alike.GetImage(id).cam_from_world.translation);
    EXPECT_EQ(a.rotation.coeffs(), alike.GetImage(id).cam_from_world.rotation.coeffs());
    largest_change = std::max(
        largest_change,
        (ProjectionCenter(a) - ProjectionCenter(weighted.GetImage(id).cam_from_world)).norm());
  }
  std::cout << "weighted poses moved up to " << largest_change << " mm\n";
  EXPECT_GT(largest_change, 1e-6);
  ExpectReferenceBitIdentical(scene_->reference, weighted);
  EXPECT_LT(PositionErrors(*scene_, weighted, {scene_->query_names[10]}).max, 0.1);
}

}  // namespace
}  // namespace anchorloc
