// Anchor and sequential registration on a small ring (60 reference images a
// pass, 200 points a copy, 30 query frames), small enough for the sanitizer
// run of .ci/run (the full ring's tests take minutes under ASan): the whole
// registrar, with and without the reference hold (windowed adjustments), and
// a checkpoint resumed.
#include <gtest/gtest.h>

#include "sfm/anchor_registration.h"
#include "sfm/ring_registration_checks.h"
#include "sfm/ring_scene.h"
#include "sfm/ring_scene_database.h"
#include "sfm/sequential_registration.h"
#include "support/test_support.h"

namespace anchorloc {
namespace {

test::RingSceneOptions SmallRing() {
  test::RingSceneOptions options;
  options.num_pattern_points = 200;
  options.num_reference_per_pass = 60;  // one image every 6 degrees
  options.num_query = 30;               // 10 to 53.5 degrees
  return options;
}

TEST(SmallRingRegistration, RegistersAndResumesAsTheUninterruptedRun) {
  const test::RingScene scene = test::MakeRingScene(SmallRing());
  test::TempDir dir("small_ring");
  test::WriteRingDatabase(scene, dir / "database.db");
  const Database database = Database::Open(dir / "database.db");

  // One anchor, 5 frames in, with the two true nearest reference images.
  Reconstruction anchored = scene.reference;
  AnchorSpec anchor;
  anchor.name = scene.query_names[5];
  for (const image_t id : test::NearestReferenceImages(scene, scene.truth.at(anchor.name), 2)) {
    anchor.reference_names.push_back(scene.reference.GetImage(id).name);
  }
  const AnchorRegistrationSummary anchors =
      RegisterAnchors(database, {anchor}, AnchorRegistrationOptions(), &anchored);
  ASSERT_EQ(anchors.num_registered, 1u);

  for (const int min_num_reference_inliers : {50, 0}) {
    SCOPED_TRACE(min_num_reference_inliers == 0 ? "hold off" : "reference hold");
    SequentialRegistrationOptions options;
    options.min_num_reference_inliers = min_num_reference_inliers;
    options.checkpoint_interval = 10;
    Reconstruction model = anchored;
    const SequentialRegistrationSummary full = test::ExpectResumeEndsAsUninterrupted(
        database, scene, scene.query_names, options, &model, 1, dir / "checkpoint");
    // Frames 0-4 backward, 6-29 forward; the ring's copies are 18 degrees
    // (47 mm of camera path) apart, so 1 mm is no copy off.
    const test::Errors errors = test::PositionErrors(scene, model, scene.query_names);
    EXPECT_GE(errors.num_registered, 28u);
    EXPECT_EQ(full.num_registered, errors.num_registered);
    EXPECT_LT(errors.median, 0.2);  // mm
    EXPECT_LT(errors.max, 1.0);     // mm
    if (min_num_reference_inliers == 0) {
      EXPECT_GE(full.num_local_bundle_adjustments, 2u);  // windowed adjustments ran
    }
    test::ExpectReferenceBitIdentical(scene.reference, model);
    model.CheckConsistency("small ring");
  }
}

}  // namespace
}  // namespace anchorloc
