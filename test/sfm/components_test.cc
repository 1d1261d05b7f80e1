// Components of registration: pair index, feature cache, spatial candidates,
// correspondence votes, the motion prior and its check against a pose at a
// repeated part of the ring.
#include <filesystem>
#include <fstream>
#include <random>
#include <unordered_set>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "sfm/anchor_registration.h"
#include "sfm/correspondences.h"
#include "sfm/feature_cache.h"
#include "sfm/frame_pose.h"
#include "sfm/motion_model.h"
#include "sfm/pair_index.h"
#include "sfm/reference_index.h"
#include "sfm/registration_common.h"
#include "sfm/retrieval_list.h"
#include "sfm/ring_scene.h"
#include "sfm/sequential_registration.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace {

TEST(VerifiedPairIndex, RanksPartnersByInliersAndIgnoresEmptyPairs) {
  std::vector<ImagePairCount> pairs;
  auto add = [&](image_t a, image_t b, size_t count) {
    ImagePairCount pair;
    pair.pair_id = ImagePairToPairId(a, b);
    pair.count = count;
    pairs.push_back(pair);
  };
  add(1, 2, 50);
  add(3, 1, 80);
  add(1, 4, 50);
  add(2, 4, 0);
  const VerifiedPairIndex index(pairs);
  EXPECT_EQ(index.NumPairs(), 3u);
  EXPECT_EQ(index.NumInliers(1, 3), 80u);
  EXPECT_EQ(index.NumInliers(3, 1), 80u);
  EXPECT_FALSE(index.HasPair(2, 4));
  const std::vector<PairPartner>& partners = index.Partners(1);
  ASSERT_EQ(partners.size(), 3u);
  EXPECT_EQ(partners[0].image_id, 3u);  // most inliers
  EXPECT_EQ(partners[1].image_id, 2u);  // tie broken by the smaller id
  EXPECT_EQ(partners[2].image_id, 4u);
  EXPECT_TRUE(index.Partners(99).empty());
}

// A new database at `path` with one camera and images 1 to num_images (no
// features yet), open for writing.
Database CreateDatabaseWithImages(const std::filesystem::path& path, image_t num_images) {
  Database database = Database::Open(path, Database::Mode::kReadWrite);
  database.WriteCamera(Camera::Create(1, CameraModelId::kSimplePinhole, 100, 64, 48), true);
  for (image_t id = 1; id <= num_images; ++id) {
    DatabaseImage image;
    image.image_id = id;
    image.name = StrCat("image", id);
    image.camera_id = 1;
    database.WriteImage(image, true);
  }
  return database;
}

TEST(FeatureCache, ReadsOnceAndEvictsLeastRecentlyUsed) {
  test::TempDir dir("feature_cache");
  {
    Database database = CreateDatabaseWithImages(dir / "database.db", 3);
    std::mt19937 rng(3);
    for (image_t id = 1; id <= 3; ++id) {
      FeatureKeypoints keypoints;
      keypoints.xy.setConstant(10 + id, 2, static_cast<float>(id));
      database.WriteKeypoints(id, keypoints);
      database.WriteDescriptors(id, test::RandomDescriptors(10 + id, &rng));
    }
  }
  const Database database = Database::Open(dir / "database.db");
  FeatureCache cache(&database, 2);
  const auto first = cache.Keypoints(1);
  EXPECT_EQ(first->size(), 11u);
  EXPECT_EQ((*first)[0], Eigen::Vector2d(1, 1));
  cache.Keypoints(1);
  EXPECT_EQ(cache.NumReads(), 1u);
  cache.Keypoints(2);
  cache.Keypoints(1);  // 1 becomes the most recent
  cache.Keypoints(3);  // evicts 2
  EXPECT_EQ(cache.NumCachedKeypoints(), 2u);
  EXPECT_EQ(cache.NumReads(), 3u);
  cache.Keypoints(1);
  EXPECT_EQ(cache.NumReads(), 3u);
  cache.Keypoints(2);
  EXPECT_EQ(cache.NumReads(), 4u);
  EXPECT_EQ(first->size(), 11u);  // still valid after eviction
  EXPECT_EQ(cache.Descriptors(3)->rows(), 13);
  EXPECT_THROW(cache.Keypoints(7), Error);
}

TEST(FeatureCache, RelativeKeypointScalesAreOverTheImagesMedianAndClamped) {
  test::TempDir dir("keypoint_scales");
  // Image 1: scales 1, 2, 4, 40 and 0.1 (median 2), as colmap stores them
  // (a rotated, scaled identity); image 2 without affine shapes.
  const std::vector<double> scales = {1.0, 2.0, 4.0, 40.0, 0.1};
  {
    Database database = CreateDatabaseWithImages(dir / "database.db", 2);
    for (image_t id = 1; id <= 2; ++id) {
      FeatureKeypoints keypoints;
      keypoints.xy.setConstant(static_cast<Eigen::Index>(scales.size()), 2, 5.0f);
      if (id == 1) {
        keypoints.affine.resize(static_cast<Eigen::Index>(scales.size()), 4);
        for (size_t i = 0; i < scales.size(); ++i) {
          const double angle = 0.3 * static_cast<double>(i);
          const double c = scales[i] * std::cos(angle), s = scales[i] * std::sin(angle);
          keypoints.affine.row(static_cast<Eigen::Index>(i)) << static_cast<float>(c),
              static_cast<float>(-s), static_cast<float>(s), static_cast<float>(c);
        }
      }
      database.WriteKeypoints(id, keypoints);
    }
  }
  const Database database = Database::Open(dir / "database.db");
  FeatureCache cache(&database, 2);
  const auto relative = cache.RelativeKeypointScales(1);
  ASSERT_EQ(relative->size(), scales.size());
  const std::vector<double> expected = {0.5, 1.0, 2.0, 4.0, 0.25};  // clamped to [0.25, 4]
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR((*relative)[i], expected[i], 1e-6) << "keypoint " << i;
  }
  EXPECT_EQ(cache.Keypoints(1)->size(), scales.size());
  EXPECT_EQ(cache.NumReads(), 1u);  // one read gives both forms
  for (const double scale : *cache.RelativeKeypointScales(2)) EXPECT_EQ(scale, 1.0);
  EXPECT_THROW(cache.RelativeKeypointScales(7), Error);
}

TEST(ReferenceCameraIndex, NearestCentresWithinViewingAngleAsBruteForce) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  Reconstruction reconstruction;
  reconstruction.AddCamera(Camera::Create(1, CameraModelId::kSimplePinhole, 100, 64, 48));
  std::vector<image_t> ids;
  for (image_t id = 1; id <= 500; ++id) {
    Image image;
    image.image_id = id;
    image.camera_id = 1;
    const Eigen::Quaterniond rotation =
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    image.cam_from_world =
        Rigid3d(rotation, 10.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    reconstruction.AddImage(image);
    ids.push_back(id);
  }
  const ReferenceCameraIndex index(reconstruction, ids);
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3d query(
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized(),
        10.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    // Brute force over all 500 (num_searched = all) must agree exactly.
    const std::vector<SpatialNeighbor> found = index.Nearest(query, 8, 70.0, 500);
    std::vector<std::pair<double, image_t>> expected;
    for (const image_t id : ids) {
      const Rigid3d& pose = reconstruction.GetImage(id).cam_from_world;
      const double cos_angle = ViewingDirection(pose).dot(ViewingDirection(query));
      if (std::acos(std::clamp(cos_angle, -1.0, 1.0)) * 180.0 / M_PI > 70.0) continue;
      expected.emplace_back(CenterDistance(pose, query), id);
    }
    std::sort(expected.begin(), expected.end());
    ASSERT_EQ(found.size(), 8u);
    for (size_t i = 0; i < found.size(); ++i) {
      EXPECT_EQ(found[i].image_id, expected[i].second);
      EXPECT_NEAR(found[i].distance, expected[i].first, 1e-9);
      EXPECT_LE(found[i].angle_deg, 70.0);
    }
  }
  // Searching only the 8 nearest centres returns those passing the angle test.
  const Rigid3d query = reconstruction.GetImage(1).cam_from_world;
  const std::vector<SpatialNeighbor> few = index.Nearest(query, 8, 70.0, 8);
  ASSERT_FALSE(few.empty());
  EXPECT_EQ(few[0].image_id, 1u);
  EXPECT_NEAR(few[0].distance, 0.0, 1e-9);
}

TEST(CorrespondenceCollector, MajorityVotePerKeypoint) {
  CorrespondenceCollector collector;
  collector.Add(5, 100);
  collector.Add(5, 200);
  collector.Add(5, 200);
  collector.Add(2, 300);
  collector.Add(2, 400);  // tie: the first voted wins
  collector.Add(9, 100);
  EXPECT_EQ(collector.NumVotes(), 6u);
  const std::vector<Correspondence2D3D> resolved = collector.Resolve();
  ASSERT_EQ(resolved.size(), 3u);
  EXPECT_EQ(resolved[0].point2D_idx, 2u);
  EXPECT_EQ(resolved[0].point3D_id, 300u);
  EXPECT_EQ(resolved[1].point2D_idx, 5u);
  EXPECT_EQ(resolved[1].point3D_id, 200u);
  EXPECT_EQ(resolved[1].num_votes, 2u);
  EXPECT_EQ(resolved[2].point3D_id, 100u);
  // Two per keypoint: the runner-up follows the winner.
  const std::vector<Correspondence2D3D> two = collector.Resolve(2);
  ASSERT_EQ(two.size(), 5u);
  EXPECT_EQ(two[0].point3D_id, 300u);
  EXPECT_EQ(two[1].point3D_id, 400u);
  EXPECT_EQ(two[2].point3D_id, 200u);
  EXPECT_EQ(two[3].point3D_id, 100u);
  EXPECT_EQ(two[3].point2D_idx, 5u);
}

TEST(CorrespondenceCollector, MatchesThroughCandidateObservations) {
  test::RingSceneOptions options;
  options.num_reference_per_pass = 12;
  options.num_query = 1;
  const test::RingScene scene = test::MakeRingScene(options);
  const image_t candidate = scene.reference_ids[0];
  const Image& image = scene.reference.GetImage(candidate);
  std::vector<FeatureMatch> matches;
  size_t expected = 0;
  for (point2D_t k = 0; k < image.points2D.size(); ++k) {
    matches.push_back({k + 1000, k});
    expected += image.points2D[k].HasPoint3D() ? 1 : 0;
  }
  CorrespondenceCollector collector;
  EXPECT_EQ(collector.AddMatches(scene.reference, candidate, matches), expected);
  for (const Correspondence2D3D& c : collector.Resolve()) {
    EXPECT_EQ(image.points2D[c.point2D_idx - 1000].point3D_id, c.point3D_id);
  }
  matches.push_back({0, static_cast<point2D_t>(image.points2D.size())});
  EXPECT_THROW(collector.AddMatches(scene.reference, candidate, matches), Error);
}

TEST(MotionModel, ConstantVelocityExtrapolationAndInterpolation) {
  const Rigid3d a = test::RingCameraPose(10.0, 150.0, 0.0, 2.0);
  const Rigid3d b = test::RingCameraPose(11.5, 150.0, 0.5, 3.0);
  const Rigid3d c = test::RingCameraPose(13.0, 150.0, 1.0, 4.0);
  // On a circle the centre step is a chord, not a straight line: compare the
  // rotation exactly and the centre to the chord's sagitta (150 mm * (1 -
  // cos 1.5 deg) * 2 = 0.1 mm).
  const Rigid3d predicted = ExtrapolatePose(a, b, 1.0);
  EXPECT_LT(RotationDifferenceDeg(predicted, c), 1e-9 + 1e-6);
  EXPECT_LT(CenterDistance(predicted, c), 0.11);
  EXPECT_LT(CenterDistance(ExtrapolatePose(a, b, 0.0), b), 1e-12);
  const Rigid3d middle = InterpolatePose(a, c, 0.5);
  EXPECT_LT(RotationDifferenceDeg(middle, b), 1e-6);
  EXPECT_LT(CenterDistance(middle, b), 0.06);
}

// The constant-velocity prior one step on from ring poses at two angles
// (degrees, 150 mm radius), the wall 50 mm away.
MotionPrior RingPrior(double previous_deg, double last_deg) {
  const Rigid3d previous = test::RingCameraPose(previous_deg, 150.0, 0.0);
  const Rigid3d last = test::RingCameraPose(last_deg, 150.0, 0.0);
  MotionPrior prior;
  prior.predicted_cam_from_world = ExtrapolatePose(previous, last, 1.0);
  prior.speed = CenterDistance(previous, last);
  prior.angular_speed_deg = RotationDifferenceDeg(previous, last);
  prior.scene_depth = 50.0;
  return prior;
}

TEST(MotionModel, RejectsAPoseOneRingCopyAwayAndAcceptsTheTrueStep) {
  // A camera moving 1.5 degrees a frame along the ring (3.9 mm); the wall is
  // 50 mm away. The true next pose passes; the same view one copy (18
  // degrees) further round the ring fails on rotation and translation.
  MotionPrior prior = RingPrior(40.0, 41.5);
  const MotionCheckOptions options;
  const Rigid3d truth = test::RingCameraPose(43.2, 150.0, 0.4, 1.0);
  const MotionCheckResult ok = CheckMotion(prior, truth, options);
  EXPECT_TRUE(ok.plausible) << ok.translation_change << " " << ok.rotation_change_deg;
  for (const double copy_deg : {18.0, -18.0}) {
    const Rigid3d wrong = truth * test::RingRotation(copy_deg).Inverse();
    const MotionCheckResult result = CheckMotion(prior, wrong, options);
    EXPECT_FALSE(result.plausible);
    EXPECT_NEAR(result.rotation_change_deg, std::abs(copy_deg) + 0.0, 3.0);
    EXPECT_GT(result.translation_change, result.translation_bound);
  }
  // After 4 missed frames the bounds widen with the steps, up to the caps,
  // which keep the copies out however long the gap.
  prior.num_steps = 5;
  EXPECT_GT(CheckMotion(prior, truth, options).translation_bound, ok.translation_bound);
  prior.num_steps = 50;
  const MotionCheckResult wide =
      CheckMotion(prior, truth * test::RingRotation(18.0).Inverse(), options);
  EXPECT_DOUBLE_EQ(wide.rotation_bound_deg, options.rotation_bound_cap_deg);
  EXPECT_DOUBLE_EQ(wide.translation_bound, 0.6 * 50.0);
  EXPECT_FALSE(wide.plausible);
}

// Relocalisation after a gap on the ring above (1.5 degrees, 3.9 mm a
// frame; depth 50 mm): the radius is 25 mm plus 3.9 mm a frame elapsed; a
// copy one swirler away (18 degrees) is 47 mm from the truth.
TEST(MotionModel, RelocalizationTakesTheOnePlaceWithinTheBoundThatClearlyWins) {
  MotionPrior prior = RingPrior(40.0, 41.5);
  const RelocalizationBoundOptions options;
  const auto ring_pose = [](double deg) { return test::RingCameraPose(deg, 150.0, 0.4, 1.0); };
  // 3 frames since the last pose: the prediction is 4.5 degrees on.
  prior.num_steps = 3.0;
  prior.predicted_cam_from_world = ring_pose(46.0);
  const Rigid3d truth = ring_pose(46.0);
  const Rigid3d copy = ring_pose(64.0);
  const Rigid3d near_truth = ring_pose(47.5);  // 3.9 mm on: the same place
  RelocalizationChoice choice = ChooseRelocalization(prior, {{copy, 90}, {truth, 100}}, options);
  EXPECT_NEAR(choice.radius, 25.0 + 3.0 * prior.speed, 1e-9);
  EXPECT_EQ(choice.decision, RelocalizationDecision::kChosen);
  EXPECT_EQ(choice.chosen, std::optional<size_t>(1));
  // A copy outside the radius that is stronger: the prediction may be what
  // is wrong, so nothing is taken.
  choice = ChooseRelocalization(prior, {{copy, 150}, {truth, 100}}, options);
  EXPECT_EQ(choice.decision, RelocalizationDecision::kAmbiguous);
  EXPECT_FALSE(choice.chosen);
  EXPECT_EQ(choice.rival, std::optional<size_t>(0));
  // The copy alone: outside the bound, refused however strong.
  choice = ChooseRelocalization(prior, {{copy, 500}}, options);
  EXPECT_EQ(choice.decision, RelocalizationDecision::kOutsideBound);
  // Two poses at one place are no rivals.
  choice = ChooseRelocalization(prior, {{truth, 100}, {near_truth, 95}}, options);
  EXPECT_EQ(choice.decision, RelocalizationDecision::kChosen);
  EXPECT_FALSE(choice.rival);
  // 10 frames since: the copy is within the radius too, and must be beaten
  // 1.5 times over.
  prior.num_steps = 10.0;
  EXPECT_EQ(ChooseRelocalization(prior, {{copy, 90}, {truth, 100}}, options).decision,
            RelocalizationDecision::kAmbiguous);
  choice = ChooseRelocalization(prior, {{copy, 90}, {truth, 140}}, options);
  EXPECT_EQ(choice.decision, RelocalizationDecision::kChosen);
  EXPECT_EQ(choice.chosen, std::optional<size_t>(1));
  EXPECT_EQ(ChooseRelocalization(prior, {}, options).decision,
            RelocalizationDecision::kNoHypothesis);
  // Near the predicted centre but facing elsewhere (a copy's view fitted
  // the wrong way round): outside the rotation bound.
  const Rigid3d turned(
      Eigen::Quaterniond(Eigen::AngleAxisd(100.0 * M_PI / 180.0, Eigen::Vector3d::UnitY())) *
          truth.rotation,
      Eigen::Vector3d::Zero());
  const Rigid3d facing_away(turned.rotation, turned.rotation * -ProjectionCenter(truth));
  choice = ChooseRelocalization(prior, {{facing_away, 300}}, options);
  EXPECT_EQ(choice.decision, RelocalizationDecision::kOutsideBound);
  EXPECT_NEAR(choice.rotation_bound_deg, 30.0 + 10.0 * prior.angular_speed_deg, 1e-9);
  RelocalizationBoundOptions invalid;
  invalid.min_inlier_ratio = 0.9;
  EXPECT_FALSE(invalid.Check());
}

// A side of a gap predicted from a piece of frames inside it: from the
// piece's end beside it, with the piece's velocity there (as
// DropPieceContradictingBothSides does); the wall 50 mm away.
MotionPrior PriorFromPiece(const Rigid3d& piece_inner, const Rigid3d& piece_end, double num_steps) {
  MotionPrior prior;
  prior.predicted_cam_from_world = ExtrapolatePose(piece_inner, piece_end, num_steps);
  prior.speed = CenterDistance(piece_inner, piece_end);
  prior.angular_speed_deg = RotationDifferenceDeg(piece_inner, piece_end);
  prior.num_steps = num_steps;
  prior.scene_depth = 50.0;
  return prior;
}

TEST(MotionModel, APieceAtACopyInAnOutAndBackGapContradictsBothSides) {
  // On the ring (150 mm radius, a copy every 18 degrees) the probe rests at
  // 0 degrees until frame 10, dashes out to 30 degrees by frame 20 and back
  // to 0 by frame 30, 3 degrees (7.9 mm) a frame; of frames 11 to 29 only 24
  // and 25 (at 18 and 15 degrees) found a pose. Interpolating frames 10 and
  // 30 predicts them at 0 degrees, where the copy of their view one swirler
  // back sits: 0 and -3 degrees.
  const auto ring = [](double deg) { return test::RingCameraPose(deg, 150.0, 0.0); };
  const Rigid3d frame10 = ring(0.0);
  const Rigid3d frame30 = ring(0.0);
  const MotionCheckOptions options;
  // The true piece comes back towards frame 30 and reaches it; frame 10, 14
  // frames back, it does not (the dash turned unseen): one side only.
  const MotionPrior true_to_30 = PriorFromPiece(ring(18.0), ring(15.0), 5.0);
  const MotionPrior true_to_10 = PriorFromPiece(ring(15.0), ring(18.0), 14.0);
  EXPECT_TRUE(CheckMotion(true_to_30, frame30, options).plausible);
  EXPECT_FALSE(CheckMotion(true_to_10, frame10, options).plausible);
  EXPECT_FALSE(PieceContradictsBothSides(true_to_10, frame10, true_to_30, frame30, options));
  // The piece at the copy moves the same way 18 degrees back: it misses frame
  // 30 by a swirler (47 mm, the bound is 30 mm) and frame 10 by far more.
  const MotionPrior copy_to_30 = PriorFromPiece(ring(0.0), ring(-3.0), 5.0);
  const MotionPrior copy_to_10 = PriorFromPiece(ring(-3.0), ring(0.0), 14.0);
  const MotionCheckResult at_30 = CheckMotion(copy_to_30, frame30, options);
  // (The centre is extrapolated along the chord: 0.2 mm off the circle.)
  EXPECT_NEAR(at_30.translation_change, 2.0 * 150.0 * std::sin(9.0 * M_PI / 180.0), 0.5);
  EXPECT_DOUBLE_EQ(at_30.translation_bound, 30.0);
  EXPECT_TRUE(PieceContradictsBothSides(copy_to_10, frame10, copy_to_30, frame30, options));
  // A side it turned away from by rotation alone is no contradiction: the
  // probe turning on the spot at frame 30 (40 degrees about its axis).
  const Rigid3d turned(
      Eigen::Quaterniond(Eigen::AngleAxisd(40.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ())) *
          frame30.rotation,
      Eigen::Vector3d::Zero());
  const Rigid3d frame30_turned(turned.rotation, turned.rotation * -ProjectionCenter(frame30));
  EXPECT_FALSE(CheckMotion(true_to_30, frame30_turned, options).plausible);
  EXPECT_FALSE(PieceContradictsBothSides(true_to_10, frame10, true_to_30, frame30_turned, options));
}

TEST(MotionModel, PlaceConfidenceIsSupportTimesTheCertaintyOfTheTrack) {
  // Support: inliers over twice the minimum (30), at most 1; an anchor's is 1.
  EXPECT_DOUBLE_EQ(PlaceConfidence(30, 30, false, true, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(PlaceConfidence(45, 30, false, true, 0.0), 0.75);
  EXPECT_DOUBLE_EQ(PlaceConfidence(400, 30, false, true, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(PlaceConfidence(0, 30, true, true, 0.0), 1.0);
  // A trusted track ignores a rival; an unconfirmed one is at most 0.5, less
  // by the rival's share, 0 where the rival is as strong or stronger.
  EXPECT_DOUBLE_EQ(PlaceConfidence(400, 30, false, true, 0.9), 1.0);
  EXPECT_DOUBLE_EQ(PlaceConfidence(400, 30, false, false, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(PlaceConfidence(400, 30, false, false, 0.5), 0.25);
  EXPECT_DOUBLE_EQ(PlaceConfidence(45, 30, false, false, 0.5), 0.1875);
  EXPECT_DOUBLE_EQ(PlaceConfidence(400, 30, false, false, 1.2), 0.0);
}

TEST(MotionModel, MedianStepOfASequenceIgnoresOneJump) {
  // Steps of 3 degrees round the ring, one jump of 60 (a second pass).
  std::vector<Rigid3d> poses;
  for (const double angle : {0.0, 3.0, 6.0, 9.0, 69.0, 72.0}) {
    poses.push_back(test::RingCameraPose(angle, 150.0, 0.0));
  }
  const MotionStep step = MedianStep(poses);
  EXPECT_NEAR(step.rotation_deg, 3.0, 1e-9);
  EXPECT_NEAR(step.distance, CenterDistance(poses[0], poses[1]), 1e-9);
  EXPECT_EQ(MedianStep({poses[0]}).distance, 0.0);
}

TEST(MotionModel, SparseSamplingWidensTheCapsToTheMotionOfAStep) {
  // Every 10th frame of the ring above: 15 degrees and 39 mm a step. The next
  // step is twice as long as the last (an uneven subsampling), so the pose is
  // 15 degrees and 39 mm from the constant-velocity prediction: beyond the
  // fixed caps (12 degrees, 30 mm), within three steps' motion.
  MotionPrior prior = RingPrior(0.0, 15.0);
  const MotionCheckOptions options;
  const MotionCheckResult step =
      CheckMotion(prior, test::RingCameraPose(45.0, 150.0, 0.0), options);
  EXPECT_GT(step.rotation_change_deg, options.rotation_bound_cap_deg);
  EXPECT_GT(step.translation_change, options.translation_bound_cap_depth_ratio * 50.0);
  EXPECT_TRUE(step.plausible) << step.translation_change << " " << step.rotation_change_deg;
  EXPECT_DOUBLE_EQ(step.rotation_bound_deg, 3.0 * prior.angular_speed_deg);
  // However long the gap, the bound stays at three steps' motion: a pose
  // four steps' rotation off the prediction is refused.
  prior.num_steps = 20;
  const MotionCheckResult far = CheckMotion(prior, test::RingCameraPose(90.0, 150.0, 0.0), options);
  EXPECT_DOUBLE_EQ(far.rotation_bound_deg, 3.0 * prior.angular_speed_deg);
  EXPECT_FALSE(far.plausible);
}

TEST(FramePose, PriorGateRecoversTheTruePoseWhenAWrongCopyDominates) {
  // 60% of the correspondences see the copy 18 degrees round the ring (as
  // from retrieval of a repeated swirler), 40% the true place: RANSAC on all
  // finds the wrong copy, the motion check rejects it, and the correspondences
  // near the prediction give back the true pose.
  std::mt19937 rng(5);
  const Camera camera = Camera::Create(1, CameraModelId::kSimplePinhole, 250.0, 320, 240);
  const Rigid3d truth = test::RingCameraPose(60.0, 150.0, 1.0, 2.0);
  const Rigid3d wrong = truth * test::RingRotation(18.0).Inverse();
  std::uniform_real_distribution<double> u(5.0, 315.0), v(5.0, 235.0), depth(40.0, 60.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  for (int i = 0; i < 500; ++i) {
    const bool wrong_copy = i % 5 < 3;
    const Rigid3d& pose = wrong_copy ? wrong : truth;
    const Eigen::Vector2d pixel(u(rng), v(rng));
    points3D.push_back(pose.Inverse() * (depth(rng) * camera.CamFromImg(pixel).homogeneous()));
    points2D.push_back(pixel + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  FramePoseOptions options;
  const std::optional<FramePoseEstimate> all =
      EstimateFramePose(camera, points2D, points3D, options);
  ASSERT_TRUE(all.has_value());
  EXPECT_LT(CenterDistance(all->cam_from_world, wrong), 0.1);

  MotionPrior prior;
  prior.predicted_cam_from_world = test::RingCameraPose(58.8, 150.0, 0.5, 1.0);
  prior.speed = 3.9;
  prior.angular_speed_deg = 1.5;
  prior.scene_depth = 50.0;
  EXPECT_FALSE(CheckMotion(prior, all->cam_from_world, MotionCheckOptions()).plausible);

  const std::vector<size_t> near = CorrespondencesNearPrior(camera, prior.predicted_cam_from_world,
                                                            points2D, points3D, /*radius_px=*/60.0);
  std::vector<Eigen::Vector2d> gated2D;
  std::vector<Eigen::Vector3d> gated3D;
  for (const size_t i : near) {
    gated2D.push_back(points2D[i]);
    gated3D.push_back(points3D[i]);
  }
  const std::optional<FramePoseEstimate> gated =
      EstimateFramePose(camera, gated2D, gated3D, options);
  ASSERT_TRUE(gated.has_value());
  EXPECT_LT(CenterDistance(gated->cam_from_world, truth), 0.05);  // mm
  EXPECT_LT(RotationDifferenceDeg(gated->cam_from_world, truth), 0.05);
  EXPECT_TRUE(CheckMotion(prior, gated->cam_from_world, MotionCheckOptions()).plausible);
  EXPECT_LT(gated->mean_reproj_error_px, 1.0);
}

TEST(FramePose, TrustedInliersAloneHoldThePoseWhereVideoPointsDrifted) {
  // 100 reference points seen from the true pose and 600 points triangulated
  // from a video whose poses drifted 0.5 mm sideways (2.5 px at 50 mm): all
  // are inliers of either pose, so the refinement on all ends near the drift;
  // the 100 reference inliers alone give back the truth.
  std::mt19937 rng(7);
  const Camera camera = Camera::Create(1, CameraModelId::kSimplePinhole, 250.0, 320, 240);
  const Rigid3d truth = test::RingCameraPose(60.0, 150.0, 1.0, 2.0);
  Rigid3d drifted = truth;
  drifted.translation += Eigen::Vector3d(0.5, 0.0, 0.0);
  std::uniform_real_distribution<double> u(5.0, 315.0), v(5.0, 235.0), depth(40.0, 60.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  std::vector<char> trusted;
  for (int i = 0; i < 700; ++i) {
    const bool reference = i % 7 == 0;
    const Rigid3d& pose = reference ? truth : drifted;
    const Eigen::Vector2d pixel(u(rng), v(rng));
    points3D.push_back(pose.Inverse() * (depth(rng) * camera.CamFromImg(pixel).homogeneous()));
    points2D.push_back(pixel + Eigen::Vector2d(noise(rng), noise(rng)));
    trusted.push_back(reference ? 1 : 0);
  }
  const FramePoseOptions options;
  std::optional<FramePoseEstimate> estimate =
      EstimateFramePose(camera, points2D, points3D, options);
  ASSERT_TRUE(estimate.has_value());
  EXPECT_GT(CenterDistance(estimate->cam_from_world, truth), 0.3);  // mm: pulled by the drift
  const Rigid3d before = estimate->cam_from_world;

  // More trusted inliers asked for than there are: nothing changes.
  FramePoseEstimate unchanged = *estimate;
  EXPECT_FALSE(
      RefineOnTrustedInliers(camera, points2D, points3D, trusted, 101, options, &unchanged));
  EXPECT_EQ(CenterDistance(unchanged.cam_from_world, before), 0.0);

  ASSERT_TRUE(
      RefineOnTrustedInliers(camera, points2D, points3D, trusted, 100, options, &*estimate));
  EXPECT_LT(CenterDistance(estimate->cam_from_world, truth), 0.1);  // mm, a fifth of the drift
  EXPECT_LT(RotationDifferenceDeg(estimate->cam_from_world, truth), 0.05);
  // The inliers are recounted over all correspondences under the new pose.
  EXPECT_GE(estimate->num_inliers, 650u);
  EXPECT_EQ(estimate->inlier_mask.size(), points2D.size());
  EXPECT_THROW(RefineOnTrustedInliers(camera, points2D, points3D, std::vector<char>(3, 1), 3,
                                      options, &*estimate),
               Error);
}

// A camera at `center` whose rows of cam_from_world's rotation (its axes in
// world coordinates) are x_axis, y_axis and their cross product.
Rigid3d CameraAt(const Eigen::Vector3d& center, const Eigen::Vector3d& x_axis,
                 const Eigen::Vector3d& y_axis) {
  Eigen::Matrix3d rotation;
  rotation.row(0) = x_axis.normalized();
  rotation.row(1) = y_axis.normalized();
  rotation.row(2) = x_axis.normalized().cross(y_axis.normalized());
  return Rigid3d(Eigen::Quaterniond(rotation), -rotation * center);
}

TEST(PointUncertainty, AShortBaselineLeavesDepthUnknownAndItsImageIsDiscounted) {
  // Units: f = 500 px, the point 10 units ahead. Two views 0.1 apart see it
  // at 0.57 degrees: its depth is ~100 times less certain than its side
  // position. Seen from the side, that depth runs along image x.
  Reconstruction model;
  const Camera camera = Camera::Create(1, CameraModelId::kSimplePinhole, 500.0, 640, 480);
  model.AddCamera(camera);
  const Eigen::Vector3d point(0.0, 0.0, 10.0);
  const Eigen::Vector3d x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  std::vector<TrackElement> pair_track;
  std::vector<TrackElement> ring_track;
  for (image_t image_id = 1; image_id <= 10; ++image_id) {
    Image image;
    image.image_id = image_id;
    image.camera_id = 1;
    image.name = std::to_string(image_id) + ".png";
    image.points2D.resize(2);
    if (image_id <= 2) {
      image.cam_from_world = CameraAt(Eigen::Vector3d(image_id == 1 ? -0.05 : 0.05, 0, 0), x, y);
      pair_track.push_back({image_id, 0});
    } else {
      // Eight views round the point at 10 units, 45 degrees apart.
      const double angle = M_PI / 4.0 * static_cast<double>(image_id - 3);
      const Eigen::Vector3d offset(std::sin(angle), 0.0, -std::cos(angle));
      image.cam_from_world = CameraAt(point + 10.0 * offset, y.cross(-offset), y);
    }
    if (image_id >= 3) ring_track.push_back({image_id, 1});
    model.AddImage(image);
  }
  const point3D_t pair_id = model.AddPoint3D(point, pair_track);
  const point3D_t ring_id = model.AddPoint3D(point, ring_track);

  const std::optional<Eigen::Matrix3d> pair = PointCovariance(model, model.GetPoint3D(pair_id));
  ASSERT_TRUE(pair.has_value());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(*pair);
  EXPECT_GT(std::abs(solver.eigenvectors().col(2).dot(z)), 0.99);  // the depth
  EXPECT_GT(std::sqrt(solver.eigenvalues()[2] / solver.eigenvalues()[0]), 50.0);

  // From the side (camera x along world z): x residuals weighted under 0.05
  // (the depth's image spans ~70 px a pixel of noise), y ones nearly 1.
  const Rigid3d side = CameraAt(Eigen::Vector3d(10, 0, 10), z, y);
  const Eigen::Matrix2d from_side = ReprojectionSqrtInformation(camera, side, point, pair);
  EXPECT_LT(from_side(0, 0), 0.05);
  EXPECT_GT(from_side(1, 1), 0.8);
  EXPECT_LT(std::abs(from_side(0, 1)), 0.01);

  // Eight views round it fix it to ~0.01 units: nearly the identity (the
  // point's own noise adds ~0.5 px to the keypoint's 1 px), in any direction.
  const std::optional<Eigen::Matrix3d> ring = PointCovariance(model, model.GetPoint3D(ring_id));
  ASSERT_TRUE(ring.has_value());
  const Eigen::Matrix2d well = ReprojectionSqrtInformation(camera, side, point, ring);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> well_solver(well);
  EXPECT_GT(well_solver.eigenvalues()[0], 0.8);
  EXPECT_LE(well_solver.eigenvalues()[1], 1.0 + 1e-9);

  // One observation (or one left by the image filter): unknown, zero weight.
  const std::unordered_set<image_t> first_only = {1};
  EXPECT_FALSE(PointCovariance(model, model.GetPoint3D(pair_id), &first_only).has_value());
  EXPECT_EQ(ReprojectionSqrtInformation(camera, side, point, std::nullopt),
            Eigen::Matrix2d::Zero());
}

}  // namespace
}  // namespace anchorloc

namespace anchorloc {
namespace {

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream stream(path);
  stream << text;
}

TEST(RetrievalList, ReadsVocabTreeRetrieverOutputAndPairLists) {
  test::TempDir dir("retrieval_list");
  WriteText(dir / "retriever.txt",
            "Reading database...\n"
            "Querying for image query/000001.png [1/2] in 0.012s\n"
            "  image_id=3, image_name=db1/000007.png, score=0.5\n"
            "  image_id=9, image_name=db2/000001.png, score=0.25\n"
            "Querying for image query/000002.png [2/2] in 0.010s\n"
            "  image_id=4, image_name=db1/000008.png, score=0.75\n");
  const auto lists = ReadRetrievalList(dir / "retriever.txt");
  ASSERT_EQ(lists.size(), 2u);
  EXPECT_EQ(lists.at("query/000001.png"),
            (std::vector<std::string>{"db1/000007.png", "db2/000001.png"}));
  EXPECT_EQ(lists.at("query/000002.png"), (std::vector<std::string>{"db1/000008.png"}));
  WriteText(dir / "pairs.txt", "# pairs\nq1 r1\nq1 r2\n\nq2 r1\n");
  const auto pairs = ReadRetrievalList(dir / "pairs.txt");
  EXPECT_EQ(pairs.at("q1"), (std::vector<std::string>{"r1", "r2"}));
  WriteText(dir / "bad.txt", "q1 r1\nq1 r2 r3\n");
  try {
    ReadRetrievalList(dir / "bad.txt");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("bad.txt:2"), std::string::npos) << error.what();
  }
}

TEST(AnchorList, ReadsNamesWithLocationKnowledgeAndRejectsRepeats) {
  test::TempDir dir("anchor_list");
  WriteText(dir / "anchors.txt",
            "# anchors\nquery/1.png\nquery/5.png db1/3.png db2/4.png  # near\n\n");
  const std::vector<AnchorSpec> anchors = ReadAnchorList(dir / "anchors.txt");
  ASSERT_EQ(anchors.size(), 2u);
  EXPECT_EQ(anchors[0].name, "query/1.png");
  EXPECT_TRUE(anchors[0].reference_names.empty());
  EXPECT_EQ(anchors[1].reference_names, (std::vector<std::string>{"db1/3.png", "db2/4.png"}));
  WriteText(dir / "repeat.txt", "a\nb\na x\n");
  EXPECT_THROW(ReadAnchorList(dir / "repeat.txt"), Error);
  WriteText(dir / "empty.txt", "# nothing\n");
  EXPECT_THROW(ReadAnchorList(dir / "empty.txt"), Error);
}

TEST(UnlinkImage, DeletesPointsLeftWithOneObservationUnlessKept) {
  Reconstruction model;
  Camera camera;
  camera.camera_id = 1;
  camera.model_id = CameraModelId::kSimplePinhole;
  camera.width = 64;
  camera.height = 48;
  camera.params = {50.0, 32.0, 24.0};
  model.AddCamera(camera);
  for (const image_t image_id : {1, 2, 3}) {
    Image image;
    image.image_id = image_id;
    image.camera_id = 1;
    image.name = std::to_string(image_id) + ".png";
    image.points2D.resize(3);
    model.AddImage(image);
  }
  const point3D_t pair = model.AddPoint3D(Eigen::Vector3d::Zero(), {{1, 0}, {2, 0}});
  const point3D_t kept = model.AddPoint3D(Eigen::Vector3d::Zero(), {{1, 1}, {3, 1}});
  const point3D_t triple = model.AddPoint3D(Eigen::Vector3d::Zero(), {{1, 2}, {2, 2}, {3, 2}});
  EXPECT_EQ(UnlinkImage(&model, 1, [kept](point3D_t id) { return id == kept; }), 1u);
  EXPECT_TRUE(model.ExistsImage(1));
  EXPECT_EQ(model.GetImage(1).NumPoints3D(), 0u);
  EXPECT_FALSE(model.ExistsPoint3D(pair));
  EXPECT_TRUE(model.ExistsPoint3D(kept));  // one observation, but kept
  ASSERT_TRUE(model.ExistsPoint3D(triple));
  EXPECT_EQ(model.GetPoint3D(triple).track.size(), 2u);
  model.CheckConsistency("test");
}

TEST(RegistrationLog, OneRowPerFrameWithTheDocumentedColumns) {
  test::TempDir dir("registration_log");
  FrameRecord anchor;
  anchor.name = "q/0.png";
  anchor.registered = true;
  anchor.method = RegistrationMethod::kAnchor;
  anchor.anchor_jump = 0.25;
  anchor.anchor_jump_deg = 0.5;
  anchor.anchor_check = AnchorCheck::kAgreed;
  anchor.confidence = TrackConfidence::kTrusted;
  anchor.state = PlaceState::kAnchor;
  anchor.place_confidence = 1.0;
  FrameRecord copy;
  copy.name = "q/2.png";
  copy.registered = true;
  copy.method = RegistrationMethod::kForward;
  copy.num_inliers = 45;
  copy.confidence = TrackConfidence::kUnconfirmed;
  copy.state = PlaceState::kUncertain;
  copy.place_confidence = 0.125;
  copy.rival_ratio = 0.5;
  copy.alternative_center = Eigen::Vector3d(41.5, -1, 0.25);
  FrameRecord failed;
  failed.name = "q/1.png";
  failed.num_spatial = 3;
  WriteRegistrationLog({anchor, failed, copy}, dir / "log.csv");
  const std::vector<std::string> lines = ReadLines(dir / "log.csv");
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0],
            "name,registered,how,spatial_candidates,retrieval_candidates,temporal_candidates,"
            "matches_2d3d,inliers,mean_reproj_error_px,ms,prior_gated,anchor_jump,"
            "anchor_jump_deg,anchor_check,track,state,confidence,rival_ratio,alt_tx,alt_ty,alt_tz");
  EXPECT_EQ(lines[1], "q/0.png,1,anchor,0,0,0,0,0,0,0,0,0.25,0.5,agreed,trusted,anchor,1,,,,");
  EXPECT_EQ(lines[2], "q/1.png,0,none,3,0,0,0,0,0,0,0,,,,,,0,,,,");
  EXPECT_EQ(lines[3],
            "q/2.png,1,forward,0,0,0,0,45,0,0,0,,,,unconfirmed,uncertain,0.125,0.5,41.5,-1,0.25");
  const std::vector<FrameRecord> read = ReadRegistrationLog(dir / "log.csv");
  ASSERT_EQ(read.size(), 3u);
  EXPECT_EQ(read[0].state, PlaceState::kAnchor);
  EXPECT_EQ(read[1].state, PlaceState::kNone);
  EXPECT_FALSE(read[1].rival_ratio.has_value());
  EXPECT_EQ(read[2].state, PlaceState::kUncertain);
  EXPECT_EQ(read[2].place_confidence, 0.125);
  EXPECT_EQ(read[2].rival_ratio, 0.5);
  EXPECT_EQ(read[2].alternative_center, copy.alternative_center);
}

}  // namespace
}  // namespace anchorloc
