// Anchor and sequential registration on the synthetic ring (test/sfm/
// ring_scene.h): accuracy against the truth, the reference left bit-identical,
// the repeated copies of the ring never winning, and the extra passes.
#include <algorithm>
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>

#include "sfm/anchor_registration.h"
#include "sfm/motion_model.h"
#include "sfm/registration_bundle.h"
#include "sfm/registration_checkpoint.h"
#include "sfm/ring_registration_checks.h"
#include "sfm/ring_scene.h"
#include "sfm/sequential_registration.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"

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
  static Reconstruction WithAnchors(const Database& database, const std::vector<int>& indices,
                                    AnchorRegistrationSummary* summary = nullptr) {
    Reconstruction model = scene_->reference;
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
    const AnchorRegistrationSummary result =
        RegisterAnchors(database, anchors, AnchorRegistrationOptions(), &model);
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

// Anchor 0 registered into a fresh copy of the scene's reference.
Reconstruction AnchorFirstFrame(const test::RingScene& scene, const Database& database) {
  Reconstruction model = scene.reference;
  AnchorSpec anchor{scene.query_names[0], {}};
  for (const image_t id : test::NearestReferenceImages(scene, scene.truth.at(anchor.name), 2)) {
    anchor.reference_names.push_back(scene.reference.GetImage(id).name);
  }
  RegisterAnchors(database, {anchor}, AnchorRegistrationOptions(), &model);
  return model;
}

TEST(RingRegistrationRepeatedParts, WrongCopiesOutvotingTheTruthNeverWin) {
  // Retrieval alone, one true reference partner against six one or two
  // copies (18 / 36 degrees) round the ring: RANSAC over all correspondences
  // often lands on a copy. The prior gate keeps every registered frame
  // within 1 mm (a copy is 62 mm away).
  test::RingSceneOptions scene_options;
  scene_options.num_true_retrieval = 1;
  scene_options.num_wrong_retrieval = 6;
  scene_options.num_query = 40;
  const test::RingScene scene = test::MakeRingScene(scene_options);
  test::TempDir dir("ring_repeated_parts");
  test::WriteRingDatabase(scene, dir / "database.db");
  const Database database = Database::Open(dir / "database.db");
  SequentialRegistrationOptions options;
  options.use_spatial_candidates = false;
  options.use_temporal_candidates = false;
  options.relocalize = false;
  options.retry_failed = false;
  options.final_ba = false;
  Reconstruction model = AnchorFirstFrame(scene, database);
  const SequentialRegistrationSummary gated =
      RegisterSequence(database, scene.query_names, options, &model);
  const Errors errors = PositionErrors(scene, model, scene.query_names);
  EXPECT_GE(errors.num_registered, scene.query_names.size() * 9 / 10);
  EXPECT_LT(errors.max, 1.0);

  options.prior_gate_radius_px = 1e6;  // every correspondence passes the gate
  Reconstruction open_gate = AnchorFirstFrame(scene, database);
  const SequentialRegistrationSummary open =
      RegisterSequence(database, scene.query_names, options, &open_gate);
  // Without the gate the copies win RANSAC: the motion check rejects them
  // frame after frame, until the stale prediction (no velocity yet, truth 15
  // degrees on) sits nearer a copy than the truth and tracking locks onto it.
  // The gate is what keeps the true place.
  EXPECT_LT(open.num_registered, gated.num_registered);
  EXPECT_GT(PositionErrors(scene, open_gate, scene.query_names).max, 10.0);
}

TEST(RingRegistrationRecovery, FailedFrameIsRetriedOnceLaterFramesAreIn) {
  // Frame 12 has database matches only with later frames and none with the
  // reference; without spatial candidates and computed matches it cannot
  // register when first reached, but can once frames 13.. are registered.
  test::RingSceneOptions scene_options;
  scene_options.num_query = 30;
  scene_options.isolated_query = 12;
  const test::RingScene scene = test::MakeRingScene(scene_options);
  test::TempDir dir("ring_retry");
  test::WriteRingDatabase(scene, dir / "database.db");
  const Database database = Database::Open(dir / "database.db");
  Reconstruction model = AnchorFirstFrame(scene, database);
  SequentialRegistrationOptions options;
  options.use_spatial_candidates = false;
  options.matching.compute_missing_matches = false;
  options.relocalize = false;
  const SequentialRegistrationSummary summary =
      RegisterSequence(database, scene.query_names, options, &model);
  EXPECT_EQ(summary.frames[12].method, RegistrationMethod::kRetry);
  EXPECT_TRUE(summary.frames[12].registered);
  EXPECT_EQ(summary.frames[13].method, RegistrationMethod::kForward);
  const Errors errors = PositionErrors(scene, model, scene.query_names);
  EXPECT_EQ(errors.num_registered, 30u);
  EXPECT_LT(errors.max, 0.5);
  // Without retries the frame stays out.
  options.retry_failed = false;
  Reconstruction no_retry = AnchorFirstFrame(scene, database);
  EXPECT_FALSE(
      RegisterSequence(database, scene.query_names, options, &no_retry).frames[12].registered);
}

TEST(RingRegistrationRecovery, RelocalisesByRetrievalAfterABlindStretch) {
  // Frames 10..15 see nothing; with priors only from frames <= 3 away,
  // frame 16 has none and is relocalised by retrieval (after 5 failures),
  // tracking resumes from it.
  test::RingSceneOptions scene_options;
  scene_options.num_query = 30;
  scene_options.blank_begin = 10;
  scene_options.blank_end = 16;
  const test::RingScene scene = test::MakeRingScene(scene_options);
  test::TempDir dir("ring_relocalise");
  test::WriteRingDatabase(scene, dir / "database.db");
  const Database database = Database::Open(dir / "database.db");
  Reconstruction model = AnchorFirstFrame(scene, database);
  SequentialRegistrationOptions options;
  options.max_temporal_gap = 3;
  options.retry_failed = false;
  const SequentialRegistrationSummary summary =
      RegisterSequence(database, scene.query_names, options, &model);
  for (int i = 10; i < 16; ++i) EXPECT_FALSE(summary.frames[i].registered) << i;
  EXPECT_EQ(summary.frames[16].method, RegistrationMethod::kRelocalized);
  EXPECT_EQ(summary.frames[17].method, RegistrationMethod::kForward);
  const Errors errors = PositionErrors(scene, model, scene.query_names);
  EXPECT_EQ(errors.num_registered, 24u);
  EXPECT_LT(errors.max, 0.5);
  // Before the stretch: tracked from the anchor. From frame 16 on: retrieval
  // alone placed the track and no anchor confirmed it, so every frame is
  // uncertain (confidence at most 0.5). Frame 16's retrieval partners one and
  // two copies round the ring gave a rival place: each frame's alternative
  // lies on the true camera circle (radius and height within 1 mm), 18 or
  // 36 degrees (within 1.5) round the axis from the truth.
  EXPECT_EQ(summary.frames[0].state, PlaceState::kAnchor);
  for (int i = 1; i < 10; ++i) {
    EXPECT_EQ(summary.frames[i].state, PlaceState::kTracked) << i;
    EXPECT_GT(summary.frames[i].place_confidence, 0.5) << i;
  }
  for (int i = 16; i < 30; ++i) {
    const FrameRecord& frame = summary.frames[i];
    EXPECT_EQ(frame.state, PlaceState::kUncertain) << i;
    EXPECT_LE(frame.place_confidence, 0.5) << i;
    ASSERT_TRUE(frame.alternative_center.has_value()) << i;
    ASSERT_TRUE(frame.rival_ratio.has_value()) << i;
    EXPECT_GT(*frame.rival_ratio, 0.0) << i;
    const Eigen::Vector3d truth = ProjectionCenter(scene.truth.at(frame.name));
    const Eigen::Vector3d& alternative = *frame.alternative_center;
    EXPECT_NEAR(alternative.head<2>().norm(), truth.head<2>().norm(), 1.0) << i;
    EXPECT_NEAR(alternative.z(), truth.z(), 1.0) << i;
    const double turn_deg = std::abs(std::remainder(std::atan2(alternative.y(), alternative.x()) -
                                                        std::atan2(truth.y(), truth.x()),
                                                    2.0 * M_PI)) *
                            180.0 / M_PI;
    EXPECT_LT(std::min(std::abs(turn_deg - 18.0), std::abs(turn_deg - 36.0)), 1.5)
        << i << ": " << turn_deg << " deg";
  }
  // Without relocalisation nothing after the stretch registers.
  options.relocalize = false;
  Reconstruction stuck = AnchorFirstFrame(scene, database);
  EXPECT_EQ(RegisterSequence(database, scene.query_names, options, &stuck).num_registered, 10u);
}

// The ring of the weak-stretch tests (30 query frames, frames 10 to 17
// weak), its database, and options that leave the stretch to bridging: no
// spatial candidates, computed matches, retries or relocalisation.
struct WeakStretch {
  WeakStretch(const test::RingSceneOptions& scene_options, const std::string& name)
      : scene(test::MakeRingScene(scene_options)), dir(name), database(Write(scene, dir)) {
    options.use_spatial_candidates = false;
    options.matching.compute_missing_matches = false;
    options.retry_failed = false;
    options.relocalize = false;
  }
  static test::RingSceneOptions SceneOptions() {
    test::RingSceneOptions scene_options;
    scene_options.num_query = 30;
    scene_options.weak_begin = 10;
    scene_options.weak_end = 18;
    return scene_options;
  }
  static Database Write(const test::RingScene& scene, const test::TempDir& dir) {
    test::WriteRingDatabase(scene, dir / "database.db");
    return Database::Open(dir / "database.db");
  }
  SequentialRegistrationSummary Register(Reconstruction* model) const {
    *model = AnchorFirstFrame(scene, database);
    return RegisterSequence(database, scene.query_names, options, model);
  }

  const test::RingScene scene;
  const test::TempDir dir;
  const Database database;
  SequentialRegistrationOptions options;
};

// Motion bounds wide enough to reach a copy of the ring's pattern.
void ReachCopies(MotionCheckOptions* motion) {
  motion->max_translation_change_depth_ratio = 10.0;
  motion->translation_bound_cap_depth_ratio = 10.0;
  motion->max_rotation_change_deg = 90.0;
  motion->rotation_bound_cap_deg = 90.0;
}

// Frames [begin, end) of the scene that `model` has more than 5 mm from the truth.
size_t NumOffTruth(const test::RingScene& scene, const Reconstruction& model, int begin, int end) {
  size_t num = 0;
  for (int i = begin; i < end; ++i) {
    const std::string& name = scene.query_names[i];
    const Image* image = model.FindImageWithName(name);
    num += image != nullptr && CenterDistance(image->cam_from_world, scene.truth.at(name)) > 5.0;
  }
  return num;
}

TEST(RingRegistrationRecovery, BridgesAWeakStretchAsOnePieceWhereTheMotionFromItsSideReaches) {
  // Frames 10..17 are weak: 20 matches with one reference image each (about
  // 14 reference points: no frame reaches 30 inliers, a relocalisation 60)
  // and matches only with each other. Without spatial candidates or computed
  // matches tracking fails there; bridging places the first 5 as one piece
  // (some 70 reference correspondences), and tracking goes on through the
  // piece's points.
  {
    WeakStretch ring(WeakStretch::SceneOptions(), "ring_bridge");
    ring.options.relocalize = true;
    ring.options.bridge_gaps = false;
    Reconstruction unbridged;
    const SequentialRegistrationSummary without = ring.Register(&unbridged);
    for (int i = 10; i < 18; ++i) EXPECT_FALSE(without.frames[i].registered) << i;

    ring.options.bridge_gaps = true;
    Reconstruction model;
    const SequentialRegistrationSummary summary = ring.Register(&model);
    for (int i = 10; i < 15; ++i) {
      EXPECT_EQ(summary.frames[i].method, RegistrationMethod::kBridged) << i;
      // A piece that no anchor confirmed: uncertain, as a relocalisation.
      EXPECT_EQ(summary.frames[i].state, PlaceState::kUncertain) << i;
    }
    for (int i = 15; i < 30; ++i) EXPECT_TRUE(summary.frames[i].registered) << i;
    const Errors errors = PositionErrors(ring.scene, model, ring.scene.query_names);
    EXPECT_EQ(errors.num_registered, 30u);
    EXPECT_LT(errors.max, 0.5);  // mm; tracked frames are within 0.1
  }
  // Each weak frame also has 20 matches with the image one copy round the
  // ring: the piece fits the copy about as well as the truth (seen: 65 and
  // 61 inliers). The copy lies beyond the motion from frame 9, on the
  // anchor's track (47 model units from the prediction, bound 24): the piece
  // is placed within it, on the truth, and reports the copy as the
  // alternative of its unconfirmed track.
  test::RingSceneOptions scene_options = WeakStretch::SceneOptions();
  scene_options.weak_num_wrong_partners = 1;
  WeakStretch ring(scene_options, "ring_bridge_ambiguous");
  ring.options.relocalize = true;
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(&model);
  for (int i = 10; i < 15; ++i) {
    const FrameRecord& frame = summary.frames[i];
    EXPECT_EQ(frame.method, RegistrationMethod::kBridged) << i;
    EXPECT_EQ(frame.state, PlaceState::kUncertain) << i;
    ASSERT_TRUE(frame.alternative_center.has_value()) << i;
    const Eigen::Vector3d truth = ProjectionCenter(ring.scene.truth.at(frame.name));
    EXPECT_GT((*frame.alternative_center - truth).norm(), 40.0) << i;  // model units
  }
  EXPECT_LT(PositionErrors(ring.scene, model, ring.scene.query_names).max, 0.5);  // mm

  // With bounds that reach the copy too, two places within them fit: the
  // piece stays out.
  ReachCopies(&ring.options.motion);
  Reconstruction loose;
  const SequentialRegistrationSummary refused = ring.Register(&loose);
  for (int i = 10; i < 18; ++i) {
    EXPECT_NE(refused.frames[i].method, RegistrationMethod::kBridged) << i;
  }
}

TEST(RingRegistrationRecovery, RefusesAPieceThatTheMotionFromItsSideCannotReach) {
  // The weak stretch of the test above, each weak frame matched with its
  // true reference image and with four one or two copies round the ring,
  // two of them at the same copy (18 degrees on): that copy has twice the
  // truth's support, so the piece's best placement is there. The motion
  // from the frame before the stretch cannot reach it (seen: 47 model units
  // and 18 degrees against bounds of 24 and 12), and the piece stays out;
  // with bounds that reach a copy, it is placed there.
  test::RingSceneOptions scene_options = WeakStretch::SceneOptions();
  scene_options.weak_num_wrong_partners = 4;
  WeakStretch ring(scene_options, "ring_bridge_copy");
  ASSERT_TRUE(ring.options.bridge_gaps);  // the default
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(&model);
  for (int i = 10; i < 18; ++i) EXPECT_FALSE(summary.frames[i].registered) << i;
  EXPECT_LT(PositionErrors(ring.scene, model, ring.scene.query_names).max, 0.5);  // mm

  // Bounds wide enough for a copy, and a margin over the other places (0.7
  // of the copy's support) of 1.2: the piece lands on the copy.
  ring.options.relocalization_bound.min_inlier_ratio = 1.2;
  ReachCopies(&ring.options.motion);
  Reconstruction loose;
  const SequentialRegistrationSummary placed = ring.Register(&loose);
  size_t num_bridged = 0;
  for (int i = 10; i < 18; ++i) {
    num_bridged += placed.frames[i].method == RegistrationMethod::kBridged;
  }
  EXPECT_GE(num_bridged, 5u);
  EXPECT_GE(NumOffTruth(ring.scene, loose, 10, 18), 5u);
}

TEST(RingRegistrationRecovery, RegistersAPieceOnlyUpToItsFarthestFrameWithSupport) {
  // The weak stretch again, its frames from 13 on without any reference
  // pair: the piece of frames 10 to 14 is placed by frames 10 to 12 alone,
  // and frames 13 and 14, whose poses the piece extrapolates, stay out.
  test::RingSceneOptions scene_options = WeakStretch::SceneOptions();
  scene_options.weak_unmatched_begin = 13;
  const WeakStretch ring(scene_options, "ring_bridge_end");
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(&model);
  for (int i = 10; i < 13; ++i) {
    EXPECT_EQ(summary.frames[i].method, RegistrationMethod::kBridged) << i;
    EXPECT_GE(summary.frames[i].num_inliers, 5u) << i;
  }
  for (int i = 13; i < 18; ++i) EXPECT_FALSE(summary.frames[i].registered) << i;
  for (int i = 18; i < 30; ++i) EXPECT_TRUE(summary.frames[i].registered) << i;
  EXPECT_LT(PositionErrors(ring.scene, model, ring.scene.query_names).max, 0.5);  // mm
}

TEST(RingRegistrationRecovery, RetriesFramesPassedOverBetweenTwoOfOneTrackOnFewerInliers) {
  // Frames 12 and 13 are weak (20 matches with one reference image each,
  // about 14 reference points; no pair with another frame): below the 30
  // inliers of tracking, they fail. Frames 11 and 14 register on the
  // anchor's track, so the retries lie between two frames of one track
  // (span 3) and need 12 inliers, near the interpolation between them.
  test::RingSceneOptions scene_options = WeakStretch::SceneOptions();
  scene_options.weak_begin = 12;
  scene_options.weak_end = 14;
  WeakStretch ring(scene_options, "ring_sandwich");
  ring.options.retry_failed = true;
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(&model);
  for (int i = 12; i < 14; ++i) {
    EXPECT_EQ(summary.frames[i].method, RegistrationMethod::kRetry) << i;
    EXPECT_EQ(summary.frames[i].state, PlaceState::kRetried) << i;
    EXPECT_GE(summary.frames[i].num_inliers, 12u) << i;
    EXPECT_LT(summary.frames[i].num_inliers, 30u) << i;
  }
  Errors errors = PositionErrors(ring.scene, model, ring.scene.query_names);
  EXPECT_EQ(errors.num_registered, 30u);
  EXPECT_LT(errors.max, 0.5);  // mm; tracked frames are within 0.1

  // With a retry's usual 30 inliers they stay out.
  ring.options.sandwich_min_num_inliers = 30;
  Reconstruction strict;
  const SequentialRegistrationSummary without = ring.Register(&strict);
  for (int i = 12; i < 14; ++i) EXPECT_FALSE(without.frames[i].registered) << i;

  // Each weak frame also matched with four images one or two copies round
  // the ring, two at the copy 18 degrees on (twice the truth's support);
  // RANSAC over all correspondences (the prior gate open) and `motion`'s
  // bounds wide enough for a copy, as in the piece test above. The copy's
  // pose (about 24 inliers) lies 47 model units and 18 degrees from the
  // interpolation, beyond the sandwich bounds (seen: 14 and 8), and stays out.
  scene_options.weak_num_wrong_partners = 4;
  WeakStretch copies(scene_options, "ring_sandwich_copy");
  copies.options.retry_failed = true;
  copies.options.prior_gate_radius_px = 1e6;
  ReachCopies(&copies.options.motion);
  Reconstruction copy_model;
  copies.Register(&copy_model);
  EXPECT_EQ(NumOffTruth(copies.scene, copy_model, 12, 14), 0u);
  // The sandwich floors as wide: the copy's pose is taken.
  copies.options.sandwich_max_translation_change_depth_ratio = 10.0;
  copies.options.sandwich_max_rotation_change_deg = 90.0;
  copies.Register(&copy_model);
  EXPECT_GE(NumOffTruth(copies.scene, copy_model, 12, 14), 1u);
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

TEST_F(RingRegistration, WindowedBundleAdjustmentKeepsTheReferenceBitIdentical) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = WithAnchors(database, {10, 11, 12, 13});
  // Perturb the anchors so the solve has work to do.
  std::vector<image_t> ids;
  for (const int i : {10, 11, 12, 13}) {
    Image& image = model.GetImage(scene_->query_ids[i]);
    image.cam_from_world.translation += Eigen::Vector3d(0.3, -0.2, 0.1);
    ids.push_back(image.image_id);
  }
  const point3D_t max_reference = [&] {
    point3D_t max_id = 0;
    for (const point3D_t id : scene_->reference.Point3DIds()) max_id = std::max(max_id, id);
    return max_id;
  }();
  const RegistrationBundleSummary summary = AdjustRegisteredFrames(
      &model, ids, [&](point3D_t id) { return id <= max_reference; }, RegistrationBundleOptions());
  ASSERT_TRUE(summary.solve.IsUsable());
  EXPECT_GT(summary.solve.num_constant_points, 0u);
  EXPECT_EQ(summary.solve.num_variable_poses, 4u);
  ExpectReferenceBitIdentical(scene_->reference, model);
  const Errors errors = PositionErrors(*scene_, model, {scene_->query_names[10]});
  EXPECT_LT(errors.max, 0.1);  // mm: the perturbation is undone
}

}  // namespace
}  // namespace anchorloc
