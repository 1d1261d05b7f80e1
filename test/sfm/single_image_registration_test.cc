// Single-image registration (the paper's baseline) on the synthetic ring
// (test/sfm/ring_scene.h): accuracy against the truth, frames independent of
// each other, the reference unchanged and no point added, retrieval lists,
// brute-force matching where the database has no pair, and bad inputs.
#include <algorithm>
#include <iostream>
#include <limits>

#include <gtest/gtest.h>

#include "sfm/frame_triangulation.h"
#include "sfm/motion_model.h"
#include "sfm/ring_scene.h"
#include "sfm/single_image_registration.h"
#include "support/reconstruction_checks.h"
#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {

using test::SameBits;

// Doubles of `pose` that differ in bits from `other`.
size_t NumDifferingBits(const Rigid3d& pose, const Rigid3d& other) {
  size_t num = 0;
  for (int k = 0; k < 4; ++k) {
    num += SameBits(pose.rotation.coeffs()[k], other.rotation.coeffs()[k]) ? 0 : 1;
  }
  for (int k = 0; k < 3; ++k) num += SameBits(pose.translation[k], other.translation[k]) ? 0 : 1;
  return num;
}

// Position errors (mm) of the frames `model` holds, sorted.
std::vector<double> PositionErrors(const test::RingScene& scene, const Reconstruction& model,
                                   const std::vector<std::string>& names) {
  std::vector<double> errors;
  for (const std::string& name : names) {
    const Image* image = model.FindImageWithName(name);
    if (image != nullptr)
      errors.push_back(CenterDistance(image->cam_from_world, scene.truth.at(name)));
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

class SingleImageRing : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    test::RingSceneOptions options;
    options.blank_begin = 30;  // frames 30..33 see only clutter
    options.blank_end = 34;
    scene_ = new test::RingScene(test::MakeRingScene(options));
    dir_ = new test::TempDir("single_image_registration");
    test::WriteRingDatabase(*scene_, *dir_ / "database.db");
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete scene_;
  }
  static test::RingScene* scene_;
  static test::TempDir* dir_;
};

test::RingScene* SingleImageRing::scene_ = nullptr;
test::TempDir* SingleImageRing::dir_ = nullptr;

TEST_F(SingleImageRing, EveryFrameThatSeesTheWallRegistersRightOrAtARepeatedCopy) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = scene_->reference;
  size_t num_progress = 0;
  const SingleImageRegistrationSummary summary =
      RegisterImagesIndependently(database, scene_->query_names, SingleImageRegistrationOptions(),
                                  &model, {}, [&](const RegistrationProgress& p) {
                                    ++num_progress;
                                    EXPECT_EQ(p.num_done, num_progress);
                                  });
  EXPECT_EQ(num_progress, scene_->query_names.size());
  ASSERT_EQ(summary.frames.size(), scene_->query_names.size());
  // 80 frames, 4 blank: every other one registers.
  EXPECT_EQ(summary.num_registered, 76u);
  for (int i = 30; i < 34; ++i) {
    EXPECT_FALSE(summary.frames[i].registered) << i;
    EXPECT_FALSE(model.ExistsImage(scene_->query_ids[i])) << i;
  }
  for (const FrameRecord& record : summary.frames) {
    if (!record.registered) continue;
    EXPECT_EQ(record.method, RegistrationMethod::kSingleImage);
    EXPECT_GE(record.num_inliers, 30u);
    EXPECT_GT(record.num_retrieval, 0u);
    EXPECT_EQ(record.num_spatial + record.num_temporal, 0u);
  }
  // Without a prior nothing tells a swirler sector from its copies: the
  // database pairs each frame with 4 true and 6 wrong reference images (one
  // or two copies away), and a frame lands where its support is largest.
  // Every registered frame sits within 0.2 mm of its true pose or of that
  // pose rotated by one or two copies (18 deg: 47 mm at the cameras); most
  // are right (seen: 59 of 76).
  size_t num_right = 0;
  size_t num_at_copy = 0;
  for (size_t i = 0; i < scene_->query_names.size(); ++i) {
    const Image* image = model.FindImageWithName(scene_->query_names[i]);
    if (image == nullptr) continue;
    const Rigid3d& truth = scene_->truth.at(scene_->query_names[i]);
    const double copy_deg = 360.0 / scene_->options.num_copies;
    double nearest_copy = std::numeric_limits<double>::infinity();
    for (const double k : {-2.0, -1.0, 1.0, 2.0}) {
      nearest_copy =
          std::min(nearest_copy,
                   CenterDistance(image->cam_from_world, truth * test::RingRotation(k * copy_deg)));
    }
    const double error = CenterDistance(image->cam_from_world, truth);
    if (error < 0.2) {
      ++num_right;  // mm; keypoint noise 0.3 px at 50 mm
    } else {
      EXPECT_LT(nearest_copy, 0.2) << "frame " << i << ": " << error << " mm from the truth";
      ++num_at_copy;
    }
  }
  EXPECT_EQ(num_right + num_at_copy, 76u);
  EXPECT_GE(num_right, 50u);
  const std::vector<double> errors = PositionErrors(*scene_, model, scene_->query_names);
  EXPECT_LT(errors[errors.size() / 2], 0.2);  // mm
  std::cout << num_right << " of 76 registered frames right, " << num_at_copy
            << " at a repeated copy\n";
}

TEST_F(SingleImageRing, LeavesTheReferenceUnchangedAndAddsNoPoint) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = scene_->reference;
  RegisterImagesIndependently(database, scene_->query_names, SingleImageRegistrationOptions(),
                              &model);
  const Reconstruction& before = scene_->reference;
  EXPECT_EQ(model.NumPoints3D(), before.NumPoints3D());
  EXPECT_EQ(model.NumCameras(), before.NumCameras());
  size_t num_differing = 0;
  for (const image_t id : before.ImageIds()) {
    num_differing +=
        NumDifferingBits(model.GetImage(id).cam_from_world, before.GetImage(id).cam_from_world);
  }
  size_t num_new_observations = 0;
  for (const point3D_t id : before.Point3DIds()) {
    ASSERT_TRUE(model.ExistsPoint3D(id));
    const Point3D& a = before.GetPoint3D(id);
    const Point3D& b = model.GetPoint3D(id);
    for (int k = 0; k < 3; ++k) num_differing += SameBits(a.xyz[k], b.xyz[k]) ? 0 : 1;
    num_differing += SameBits(a.error, b.error) ? 0 : 1;
    num_new_observations += b.track.size() - a.track.size();
  }
  EXPECT_EQ(num_differing, 0u);
  // The frames' inliers are linked to the reference points they see.
  EXPECT_GT(num_new_observations, 76u * 30u);
  // Each linked frame keypoint points at a point whose track names it.
  for (const image_t id : scene_->query_ids) {
    if (!model.ExistsImage(id)) continue;
    for (point2D_t k = 0; k < model.GetImage(id).points2D.size(); ++k) {
      const Point2D& point2D = model.GetImage(id).points2D[k];
      if (!point2D.HasPoint3D()) continue;
      EXPECT_TRUE(TrackHasImage(model.GetPoint3D(point2D.point3D_id), id));
    }
  }
}

TEST_F(SingleImageRing, EachFrameIsIndependentOfTheOthers) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction all = scene_->reference;
  RegisterImagesIndependently(database, scene_->query_names, SingleImageRegistrationOptions(),
                              &all);
  // The same frames in reverse order, and frame 50 alone, give bit-identical poses.
  std::vector<std::string> reversed(scene_->query_names.rbegin(), scene_->query_names.rend());
  Reconstruction backwards = scene_->reference;
  RegisterImagesIndependently(database, reversed, SingleImageRegistrationOptions(), &backwards);
  Reconstruction alone = scene_->reference;
  RegisterImagesIndependently(database, {scene_->query_names[50]}, SingleImageRegistrationOptions(),
                              &alone);
  size_t num_differing = 0;
  size_t num_compared = 0;
  for (const image_t id : scene_->query_ids) {
    ASSERT_EQ(all.ExistsImage(id), backwards.ExistsImage(id));
    if (!all.ExistsImage(id)) continue;
    num_differing +=
        NumDifferingBits(all.GetImage(id).cam_from_world, backwards.GetImage(id).cam_from_world);
    ++num_compared;
  }
  EXPECT_EQ(num_compared, 76u);
  EXPECT_EQ(num_differing, 0u);
  const image_t id50 = scene_->query_ids[50];
  ASSERT_TRUE(alone.ExistsImage(id50));
  EXPECT_EQ(
      NumDifferingBits(all.GetImage(id50).cam_from_world, alone.GetImage(id50).cam_from_world), 0u);
}

TEST_F(SingleImageRing, RetrievalListReplacesTheDatabaseRanking) {
  const Database database = Database::Open(*dir_ / "database.db");
  const std::vector<std::string> frames = {scene_->query_names[5], scene_->query_names[40]};
  // Frame 5: an empty list (no candidate, so no pose); frame 40: its three
  // true nearest reference images.
  std::map<image_t, std::vector<image_t>> retrieval;
  retrieval[scene_->query_ids[5]] = {};
  retrieval[scene_->query_ids[40]] =
      test::NearestReferenceImages(*scene_, scene_->truth.at(frames[1]), 3);
  Reconstruction model = scene_->reference;
  const SingleImageRegistrationSummary summary = RegisterImagesIndependently(
      database, frames, SingleImageRegistrationOptions(), &model, retrieval);
  EXPECT_FALSE(summary.frames[0].registered);
  EXPECT_EQ(summary.frames[0].num_retrieval, 0u);
  ASSERT_TRUE(summary.frames[1].registered);
  EXPECT_LE(summary.frames[1].num_retrieval, 3u);
  EXPECT_LT(PositionErrors(*scene_, model, {frames[1]}).at(0), 0.2);  // mm
}

TEST_F(SingleImageRing, ComputesBruteForceMatchesWhereTheDatabaseHasNoPair) {
  const Database database = Database::Open(*dir_ / "database.db");
  SingleImageRegistrationOptions options;
  options.matching.use_database_matches = false;
  std::map<image_t, std::vector<image_t>> retrieval;
  std::vector<std::string> frames;
  for (const int i : {12, 45, 70}) {
    frames.push_back(scene_->query_names[i]);
    retrieval[scene_->query_ids[i]] =
        test::NearestReferenceImages(*scene_, scene_->truth.at(frames.back()), 4);
  }
  Reconstruction model = scene_->reference;
  const SingleImageRegistrationSummary summary =
      RegisterImagesIndependently(database, frames, options, &model, retrieval);
  EXPECT_EQ(summary.num_registered, 3u);
  const std::vector<double> errors = PositionErrors(*scene_, model, frames);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_LT(errors.back(), 0.5);  // mm
  // Without computing them, no pair, no pose.
  options.matching.compute_missing_matches = false;
  Reconstruction without = scene_->reference;
  EXPECT_EQ(
      RegisterImagesIndependently(database, frames, options, &without, retrieval).num_registered,
      0u);
}

TEST_F(SingleImageRing, FramesInTheModelAreKeptAsTheyAre) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = scene_->reference;
  RegisterImagesIndependently(database, {scene_->query_names[20]}, SingleImageRegistrationOptions(),
                              &model);
  const Rigid3d pose20 = model.GetImage(scene_->query_ids[20]).cam_from_world;
  const SingleImageRegistrationSummary summary =
      RegisterImagesIndependently(database, {scene_->query_names[20], scene_->query_names[21]},
                                  SingleImageRegistrationOptions(), &model);
  EXPECT_EQ(summary.frames[0].method, RegistrationMethod::kAnchor);
  EXPECT_TRUE(summary.frames[1].registered);
  EXPECT_EQ(NumDifferingBits(model.GetImage(scene_->query_ids[20]).cam_from_world, pose20), 0u);
}

TEST_F(SingleImageRing, BadInputsThrowNamingTheProblem) {
  const Database database = Database::Open(*dir_ / "database.db");
  Reconstruction model = scene_->reference;
  const auto message = [&](const std::vector<std::string>& frames,
                           const SingleImageRegistrationOptions& options) -> std::string {
    try {
      RegisterImagesIndependently(database, frames, options, &model);
    } catch (const Error& error) {
      return error.what();
    }
    return "";
  };
  EXPECT_NE(message({"query/missing.png"}, {}).find("query/missing.png"), std::string::npos);
  EXPECT_NE(message({scene_->query_names[0], scene_->query_names[0]}, {}).find("twice"),
            std::string::npos);
  SingleImageRegistrationOptions bad;
  bad.num_retrieval_candidates = 0;
  EXPECT_NE(message({scene_->query_names[0]}, bad).find("SingleImageRegistration"),
            std::string::npos);
  EXPECT_EQ(model.NumImages(), scene_->reference.NumImages());
}

}  // namespace
}  // namespace anchorloc
