// Sequential registration on the synthetic ring (test/sfm/ring_scene.h)
// where tracking breaks: wrong copies of the repeated pattern outvoting the
// truth, a frame retried once later frames are in, relocalisation after a
// blind stretch, a weak stretch bridged as one floating piece (or refused
// where a copy fits), a piece relocalised in a gap, tracking across a long
// gap, frames tracked back from a frame after a gap, frames passed over
// between two of one track, a weak frame tracked across a gap registered
// again once the gap is filled, frames passed over between two tracks that
// agree, a sudden turn beyond the motion bound, and a weak retry that a
// frame beside it cannot reach.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sfm/anchor_registration.h"
#include "sfm/motion_model.h"
#include "sfm/ring_registration_checks.h"
#include "sfm/ring_scene.h"
#include "sfm/sequential_registration.h"
#include "support/test_support.h"

namespace anchorloc {
namespace {

using test::Errors;
using test::PositionErrors;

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

// Writes the scene's database into `dir` and opens it.
Database WriteRingDatabaseIn(const test::RingScene& scene, const test::TempDir& dir) {
  test::WriteRingDatabase(scene, dir / "database.db");
  return Database::Open(dir / "database.db");
}

// A 30-frame ring whose query frames [blank_begin, blank_end) see nothing
// (200 clutter keypoints), its database, and its registration from anchor 0.
struct BlindStretch {
  BlindStretch(int blank_begin, int blank_end, const std::string& name)
      : scene(test::MakeRingScene(SceneOptions(blank_begin, blank_end))),
        dir(name),
        database(WriteRingDatabaseIn(scene, dir)) {}
  static test::RingSceneOptions SceneOptions(int blank_begin, int blank_end) {
    test::RingSceneOptions scene_options;
    scene_options.num_query = 30;
    scene_options.blank_begin = blank_begin;
    scene_options.blank_end = blank_end;
    return scene_options;
  }
  SequentialRegistrationSummary Register(const SequentialRegistrationOptions& options,
                                         Reconstruction* model) const {
    *model = AnchorFirstFrame(scene, database);
    return RegisterSequence(database, scene.query_names, options, model);
  }

  const test::RingScene scene;
  const test::TempDir dir;
  const Database database;
};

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

// A ring (by default that of the weak-stretch tests: 30 query frames, frames
// 10 to 17 weak), its database, and options that leave what tracking cannot
// place to bridging: no spatial candidates, computed matches, retries or
// relocalisation.
struct WeakStretch {
  WeakStretch(const test::RingSceneOptions& scene_options, const std::string& name)
      : scene(test::MakeRingScene(scene_options)),
        dir(name),
        database(WriteRingDatabaseIn(scene, dir)) {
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
  SequentialRegistrationSummary Register(Reconstruction* model) const {
    *model = AnchorFirstFrame(scene, database);
    return RegisterSequence(database, scene.query_names, options, model);
  }

  const test::RingScene scene;
  const test::TempDir dir;
  const Database database;
  SequentialRegistrationOptions options;
};

// Frames 12 and 13 of 30 weak (20 matches with one reference image each,
// about 14 reference points; no pair with another frame).
test::RingSceneOptions WeakFramesTwelveAndThirteen() {
  test::RingSceneOptions scene_options = WeakStretch::SceneOptions();
  scene_options.weak_begin = 12;
  scene_options.weak_end = 14;
  return scene_options;
}

// Frame 12 of 30 with database matches only with later frames and none with
// the reference: without spatial candidates and computed matches it cannot
// register when first reached, but can once frames 13.. are registered.
test::RingSceneOptions IsolatedFrameSceneOptions() {
  test::RingSceneOptions scene_options;
  scene_options.num_query = 30;
  scene_options.isolated_query = 12;
  return scene_options;
}

TEST(RingRegistrationRecovery, FailedFrameIsRetriedOnceLaterFramesAreIn) {
  WeakStretch ring(IsolatedFrameSceneOptions(), "ring_retry");
  ring.options.retry_failed = true;
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(&model);
  EXPECT_EQ(summary.frames[12].method, RegistrationMethod::kRetry);
  EXPECT_TRUE(summary.frames[12].registered);
  EXPECT_EQ(summary.frames[13].method, RegistrationMethod::kForward);
  const Errors errors = PositionErrors(ring.scene, model, ring.scene.query_names);
  EXPECT_EQ(errors.num_registered, 30u);
  EXPECT_LT(errors.max, 0.5);
  // Without retries the frame stays out.
  ring.options.retry_failed = false;
  Reconstruction no_retry;
  EXPECT_FALSE(ring.Register(&no_retry).frames[12].registered);
}

TEST(RingRegistrationRecovery, WeakFrameTrackedAcrossAGapIsRegisteredAgainOnceTheGapIsFilled) {
  // As above: frame 12 fails when first reached and is retried at the end;
  // frame 13 is tracked across that gap, from the points of frames up to 11.
  // With every frame counting as weak, 13 is registered again next to the
  // retried 12, with its points too, and that pose (more inliers) is kept.
  WeakStretch ring(IsolatedFrameSceneOptions(), "ring_weak_retry");
  ring.options.retry_failed = true;
  ring.options.retry_weak_frames = false;
  Reconstruction once;
  const SequentialRegistrationSummary tracked = ring.Register(&once);
  ASSERT_EQ(tracked.frames[12].method, RegistrationMethod::kRetry);
  ASSERT_EQ(tracked.frames[13].method, RegistrationMethod::kForward);
  EXPECT_EQ(tracked.num_weak_frames_replaced, 0u);

  ring.options.retry_weak_frames = true;
  ring.options.weak_frame_max_inliers = 1000000;
  Reconstruction again;
  const SequentialRegistrationSummary summary = ring.Register(&again);
  EXPECT_EQ(summary.frames[13].method, RegistrationMethod::kRetry);
  EXPECT_GT(summary.frames[13].num_inliers, tracked.frames[13].num_inliers);
  // Only 13 was tracked across the gap; 14, tracked from 13, is not again.
  EXPECT_EQ(summary.num_weak_frames_replaced, 1u);
  EXPECT_EQ(summary.frames[11].method, RegistrationMethod::kForward);
  EXPECT_EQ(summary.frames[14].method, RegistrationMethod::kForward);
  const Errors errors = PositionErrors(ring.scene, again, ring.scene.query_names);
  EXPECT_EQ(errors.num_registered, 30u);
  EXPECT_LT(errors.max, 0.5);  // mm, as above
}

TEST(RingRegistrationRecovery,
     ASuddenTurnBeyondTheRotationBoundIsTrackedWhereThePointsOfTheFrameBeforeFitIt) {
  // At frame 15 of 30 the probe turns 20 degrees on its way round the ring:
  // beyond the motion check's rotation bound (at most 12 degrees at this
  // pace), its centre within the translation bound. The points its matches
  // with frame 14 reach fit that turn, so it is tracked forward on the
  // anchor's track.
  test::RingSceneOptions scene_options;
  scene_options.num_query = 30;
  scene_options.turn_begin = 15;
  scene_options.turn_yaw_deg = 20.0;
  const test::RingScene scene = test::MakeRingScene(scene_options);
  const test::TempDir dir("ring_sudden_turn");
  const Database database = WriteRingDatabaseIn(scene, dir);
  SequentialRegistrationOptions options;
  ASSERT_GT(scene_options.turn_yaw_deg, options.motion.rotation_bound_cap_deg);
  Reconstruction model = AnchorFirstFrame(scene, database);
  const SequentialRegistrationSummary summary =
      RegisterSequence(database, scene.query_names, options, &model);
  for (const int i : {14, 15, 16}) {
    EXPECT_EQ(summary.frames[i].method, RegistrationMethod::kForward) << i;
    EXPECT_EQ(summary.frames[i].confidence, TrackConfidence::kTrusted) << i;
  }
  const Errors errors = PositionErrors(scene, model, scene.query_names);
  EXPECT_EQ(errors.num_registered, 30u);
  EXPECT_LT(errors.max, 0.5);  // mm
  // Without that evidence the motion check refuses the turn: frame 15 is
  // registered otherwise (a retry or a relocalisation) or not at all. (In
  // this scene, frames 15 to 29 then end one copy away, 47 mm off: the
  // relocalisation after the failures picks the copy.)
  options.verify_turns_by_tracking = false;
  Reconstruction refused = AnchorFirstFrame(scene, database);
  EXPECT_NE(RegisterSequence(database, scene.query_names, options, &refused).frames[15].method,
            RegistrationMethod::kForward);
}

TEST(RingRegistrationRecovery, RelocalisesByRetrievalAfterABlindStretch) {
  // Frames 10..15 see nothing; with priors only from frames <= 3 away,
  // frame 16 has none and is relocalised by retrieval (after 5 failures),
  // tracking resumes from it.
  const BlindStretch ring(10, 16, "ring_relocalise");
  const test::RingScene& scene = ring.scene;
  SequentialRegistrationOptions options;
  options.max_temporal_gap = 3;
  options.retry_failed = false;
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(options, &model);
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
  Reconstruction stuck;
  EXPECT_EQ(ring.Register(options, &stuck).num_registered, 10u);
}

TEST(RingRegistrationRecovery, TrackingAcrossALongGapStartsATrackOfItsOwn) {
  // Frames 10 to 21 see nothing; frame 22 is tracked from frame 9, 13 frames
  // back (beyond bridge_window_frames, 10): it needs a relocalisation's 60
  // inliers (it has some 300) and starts an unconfirmed track of its own,
  // which the frames after it follow (uncertain). Without the rule they stay
  // on the anchor's track (tracked).
  const BlindStretch ring(10, 22, "ring_far_tracking");
  SequentialRegistrationOptions options;
  options.retry_failed = false;
  options.relocalize = false;
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(options, &model);
  EXPECT_EQ(summary.frames[22].method, RegistrationMethod::kForward);
  EXPECT_GE(summary.frames[22].num_inliers, 60u);
  for (int i = 22; i < 30; ++i) {
    EXPECT_EQ(summary.frames[i].state, PlaceState::kUncertain) << i;
    EXPECT_EQ(summary.frames[i].confidence, TrackConfidence::kUnconfirmed) << i;
  }
  EXPECT_LT(PositionErrors(ring.scene, model, ring.scene.query_names).max, 0.5);  // mm

  options.far_tracking_starts_track = false;
  Reconstruction trusting;
  const SequentialRegistrationSummary kept = ring.Register(options, &trusting);
  for (int i = 22; i < 30; ++i) EXPECT_EQ(kept.frames[i].state, PlaceState::kTracked) << i;
}

TEST(RingRegistrationRecovery, RetriesFramesPassedOverBetweenTwoTracksThatAgree) {
  // Frames 12 and 13 are weak, as above. With priors only from frames <= 2
  // away, frame 14 has none; after the failures it is relocalised by
  // retrieval, on a track of its own. That track and the anchor's agree
  // across the gap (each side a plausible motion from the other), so the
  // retries of 12 and 13 lie between two frames that bound them, and need
  // 12 inliers.
  WeakStretch ring(WeakFramesTwelveAndThirteen(), "ring_sandwich_tracks");
  ring.options.retry_failed = true;
  ring.options.relocalize = true;
  ring.options.max_consecutive_failures = 2;
  ring.options.max_temporal_gap = 2;
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(&model);
  ASSERT_EQ(summary.frames[14].method, RegistrationMethod::kRelocalized);
  for (int i = 12; i < 14; ++i) {
    EXPECT_EQ(summary.frames[i].method, RegistrationMethod::kRetry) << i;
    EXPECT_LT(summary.frames[i].num_inliers, 30u) << i;
  }
  const Errors errors = PositionErrors(ring.scene, model, ring.scene.query_names);
  EXPECT_EQ(errors.num_registered, 30u);
  EXPECT_LT(errors.max, 0.5);  // mm, as above

  // Sandwiched only between two frames of one track, they stay out.
  ring.options.sandwich_across_agreeing_tracks = false;
  Reconstruction one_track;
  const SequentialRegistrationSummary without = ring.Register(&one_track);
  for (int i = 12; i < 14; ++i) EXPECT_FALSE(without.frames[i].registered) << i;
}

TEST(RingRegistrationRecovery, TracksBackFromAFrameRelocalisedAfterAGap) {
  // Frames 10 to 12 see nothing; with priors only from frames <= 3 away,
  // frame 13 has none and fails too, and frame 14, the 5th failure, is
  // relocalised by retrieval. Frame 13 is then tracked back from it, and
  // frame 12 (blind) ends that. Without retries, nothing else would register
  // frame 13.
  const BlindStretch ring(10, 13, "ring_track_back");
  SequentialRegistrationOptions options;
  options.max_temporal_gap = 3;
  options.retry_failed = false;
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(options, &model);
  for (int i = 10; i < 13; ++i) EXPECT_FALSE(summary.frames[i].registered) << i;
  EXPECT_EQ(summary.frames[14].method, RegistrationMethod::kRelocalized);
  EXPECT_EQ(summary.frames[13].method, RegistrationMethod::kBackward);
  // On the relocalised frame's unconfirmed track.
  EXPECT_EQ(summary.frames[13].state, PlaceState::kUncertain);
  const Errors errors = PositionErrors(ring.scene, model, ring.scene.query_names);
  EXPECT_EQ(errors.num_registered, 27u);
  EXPECT_LT(errors.max, 0.5);  // mm

  options.track_back_after_gaps = false;
  Reconstruction forward_only;
  EXPECT_FALSE(ring.Register(options, &forward_only).frames[13].registered);
}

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

// Frames 10 to 14 see nothing and 15 to 26 are weak (the stretch of the
// tests above), pieces of at most 5 frames (bridge_window_frames): no frame
// beside the anchor's track starts a piece, so the weak frames can only be
// placed by a piece with no side, 6 frames after frame 9.
struct GapThenWeakStretch : WeakStretch {
  GapThenWeakStretch(int blank_end, int num_wrong_partners, const std::string& name)
      : WeakStretch(SceneOptions(blank_end, num_wrong_partners), name) {
    options.relocalize = true;
    options.bridge_window_frames = 5;
  }
  static test::RingSceneOptions SceneOptions(int blank_end, int num_wrong_partners) {
    test::RingSceneOptions scene_options = WeakStretch::SceneOptions();
    scene_options.blank_begin = 10;
    scene_options.blank_end = blank_end;
    scene_options.weak_begin = blank_end;
    scene_options.weak_end = 27;
    scene_options.weak_num_wrong_partners = num_wrong_partners;
    return scene_options;
  }
};

TEST(RingRegistrationRecovery, RelocalisesAPieceInAGapWithinTheMotionBeforeIt) {
  // A weak frame has about 14 reference points, below a relocalisation's
  // 60: at the 10th failure in a row (frame 19) frames 15 to 19 join as a
  // piece (seen: 62 inliers), 6 frames after frame 9 (a piece beside frame 9
  // would start 6 frames from it, beyond bridge_max_side_gap), and are
  // registered as relocalised on a track of their own; tracking goes on
  // from them.
  {
    GapThenWeakStretch ring(15, 0, "ring_piece_relocalised");
    ring.options.relocalize_pieces = false;
    Reconstruction without;
    const SequentialRegistrationSummary stuck = ring.Register(&without);
    for (int i = 10; i < 27; ++i) EXPECT_FALSE(stuck.frames[i].registered) << i;

    ring.options.relocalize_pieces = true;
    Reconstruction model;
    const SequentialRegistrationSummary summary = ring.Register(&model);
    for (int i = 10; i < 15; ++i) EXPECT_FALSE(summary.frames[i].registered) << i;
    for (int i = 15; i < 20; ++i) {
      EXPECT_EQ(summary.frames[i].method, RegistrationMethod::kRelocalized) << i;
      EXPECT_EQ(summary.frames[i].state, PlaceState::kUncertain) << i;
    }
    for (int i = 20; i < 30; ++i) EXPECT_TRUE(summary.frames[i].registered) << i;
    EXPECT_LT(PositionErrors(ring.scene, model, ring.scene.query_names).max, 0.5);  // mm
  }
  // Each weak frame also matched with four images one or two copies round
  // the ring, two at the copy 18 degrees on: the piece's best placement is
  // there, inside the relocalisation bound 6 frames on, but beyond the
  // translation bound of frame 9 on the anchor's track: the piece stays out.
  // With that bound wide enough for a copy and a margin over the other places
  // of 1.2, the copy is taken.
  GapThenWeakStretch copies(15, 4, "ring_piece_copy");
  Reconstruction model;
  const SequentialRegistrationSummary summary = copies.Register(&model);
  for (int i = 15; i < 27; ++i) {
    EXPECT_NE(summary.frames[i].method, RegistrationMethod::kRelocalized) << i;
  }
  EXPECT_EQ(NumOffTruth(copies.scene, model, 0, 30), 0u);
  ReachCopies(&copies.options.motion);
  copies.options.relocalization_bound.min_inlier_ratio = 1.2;
  Reconstruction loose;
  copies.Register(&loose);
  EXPECT_GE(NumOffTruth(copies.scene, loose, 15, 25), 5u);
}

TEST(RingRegistrationRecovery, RetriesFramesPassedOverBetweenTwoOfOneTrackOnFewerInliers) {
  // Frames 12 and 13 are weak (20 matches with one reference image each,
  // about 14 reference points; no pair with another frame): below the 30
  // inliers of tracking, they fail. Frames 11 and 14 register on the
  // anchor's track, so the retries lie between two frames of one track
  // (span 3) and need 12 inliers, near the interpolation between them.
  test::RingSceneOptions scene_options = WeakFramesTwelveAndThirteen();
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

TEST(RingRegistrationRecovery, AWeakRetryThatARegisteredFrameBesideItCannotReachIsTakenOut) {
  // The probe dashes 11 degrees a frame at frames 12 and 13 (1.5 elsewhere),
  // which are weak and match only a reference image one copy on (45
  // matches). Both fail when first reached; tracking comes back to 14 from a
  // relocalisation after the gap. The retry of 12 then predicts it between
  // 11 and 14, 7 degrees a step, a bound wide enough for the copy: 30
  // inliers there, 47 mm off. Frame 11's own motion cannot reach that pose,
  // so the weak retry is taken out.
  test::RingSceneOptions scene_options = WeakFramesTwelveAndThirteen();
  scene_options.dash_begin = 12;
  scene_options.dash_end = 14;
  scene_options.dash_step_deg = 11.0;
  scene_options.weak_num_true_partners = 0;
  scene_options.weak_num_wrong_partners = 1;
  scene_options.weak_max_matches = 45;
  scene_options.num_wrong_retrieval = 0;  // no copy for the other frames
  WeakStretch ring(scene_options, "ring_weak_retry_contradicted");
  ring.options.retry_failed = true;
  ring.options.relocalize = true;
  ring.options.sandwich_max_span = 2;       // 12 and 13 are no sandwich
  ring.options.prior_gate_radius_px = 1e6;  // the copy's correspondences pass
  Reconstruction model;
  const SequentialRegistrationSummary summary = ring.Register(&model);
  EXPECT_FALSE(summary.frames[12].registered);
  EXPECT_EQ(NumOffTruth(ring.scene, model, 0, 30), 0u);
  const Errors errors = PositionErrors(ring.scene, model, ring.scene.query_names);
  EXPECT_GE(errors.num_registered, 28u);
  EXPECT_LT(errors.max, 0.5);  // mm

  // Kept, the retry stays on the copy.
  ring.options.drop_contradicted_weak_retries = false;
  Reconstruction kept;
  const SequentialRegistrationSummary without = ring.Register(&kept);
  ASSERT_EQ(without.frames[12].method, RegistrationMethod::kRetry);
  EXPECT_LT(without.frames[12].num_inliers, 60u);
  EXPECT_EQ(NumOffTruth(ring.scene, kept, 12, 13), 1u);
}

}  // namespace
}  // namespace anchorloc
