// Our matchers on real COLMAP 3.8 SIFT features of a rendered scene, checked
// against colmap's own CPU exhaustive matcher.
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "features/guided_matching.h"
#include "features/matching.h"
#include "scene/database.h"
#include "support/test_support.h"
#include "synthetic/test_scene.h"

namespace anchorloc {
namespace {

using MatchSet = std::set<std::pair<point2D_t, point2D_t>>;

MatchSet ToSet(const FeatureMatches& matches) {
  MatchSet set;
  for (Eigen::Index i = 0; i < matches.rows(); ++i) {
    set.emplace(matches(i, 0), matches(i, 1));
  }
  return set;
}

MatchSet ToSet(const std::vector<FeatureMatch>& matches) {
  MatchSet set;
  for (const FeatureMatch& match : matches) {
    set.emplace(match.point2D_idx1, match.point2D_idx2);
  }
  return set;
}

size_t CountShared(const MatchSet& a, const MatchSet& b) {
  size_t num_shared = 0;
  for (const auto& match : a) {
    num_shared += b.count(match);
  }
  return num_shared;
}

class ColmapMatchingTest : public ::testing::Test {
 protected:
  // Renders 4 frames once, runs colmap's CPU extraction and exhaustive
  // matching (raw matches in `matches`, verified in `two_view_geometries`).
  static void SetUpTestSuite() {
    dir_ = new test::TempDir("colmap_matching");
    TestSceneOptions options;
    options.num_frames = 4;
    options.width = 640;
    options.height = 480;
    truth_ = new Reconstruction(RenderTestScene(options, dir_->path()));
    const std::string database = test::ShellQuote((*dir_ / "database.db").string());
    const std::string images = test::ShellQuote((*dir_ / "images").string());
    test::CommandResult result = test::RunColmap(
        "feature_extractor --database_path " + database + " --image_path " + images +
        " --ImageReader.single_camera 1 --SiftExtraction.use_gpu 0"
        " --SiftExtraction.num_threads 2");
    ASSERT_EQ(result.exit_code, 0) << result.output;
    result = test::RunColmap("exhaustive_matcher --database_path " + database +
                             " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2");
    ASSERT_EQ(result.exit_code, 0) << result.output;
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete dir_;
  }

  static test::TempDir* dir_;
  static Reconstruction* truth_;
};

test::TempDir* ColmapMatchingTest::dir_ = nullptr;
Reconstruction* ColmapMatchingTest::truth_ = nullptr;

// The acceptance test: >= 98% of colmap's raw matches of every pair
// are among our brute-force matches. colmap's CPU matcher searches
// approximately (FLANN kd-trees), ours exactly, so a few of its matches
// differ (seen: 99.2-99.8% shared, counts within 3); our count must be
// within 5% of colmap's.
TEST_F(ColmapMatchingTest, BruteForceContainsColmapRawMatches) {
  const Database database(*dir_ / "database.db");
  const std::vector<image_t> image_ids = database.ReadAllImageIds();
  ASSERT_EQ(image_ids.size(), 4u);
  int num_pairs = 0;
  for (size_t a = 0; a < image_ids.size(); ++a) {
    for (size_t b = a + 1; b < image_ids.size(); ++b) {
      const MatchSet colmap = ToSet(database.ReadMatches(image_ids[a], image_ids[b]));
      if (colmap.size() < 100) {
        continue;
      }
      const MatchSet ours = ToSet(MatchDescriptors(database.ReadDescriptors(image_ids[a]),
                                                   database.ReadDescriptors(image_ids[b]), {}));
      const double shared = static_cast<double>(CountShared(colmap, ours)) / colmap.size();
      EXPECT_GE(shared, 0.98) << "pair " << image_ids[a] << "-" << image_ids[b] << ": "
                              << colmap.size() << " colmap matches, " << ours.size() << " ours";
      EXPECT_NEAR(static_cast<double>(ours.size()), static_cast<double>(colmap.size()),
                  0.05 * colmap.size());
      ++num_pairs;
    }
  }
  EXPECT_GE(num_pairs, 3);
}

// With the true poses, colmap's verified inliers satisfy our epipolar check
// (seen: 99.4-100% within 4 px), and epipolar-guided matching finds most of
// them (seen: 99.2-99.9%) plus more (seen: 11-15% more matches in all).
TEST_F(ColmapMatchingTest, TruePosesExplainColmapInliers) {
  const Database database(*dir_ / "database.db");
  const Camera& camera = truth_->GetCamera(truth_->CameraIds().front());
  int num_pairs = 0;
  for (const ImagePairCount& pair : database.ReadVerifiedImagePairs()) {
    if (pair.count < 100) {
      continue;
    }
    const DatabaseImage image1 = database.ReadImage(pair.image_id1);
    const DatabaseImage image2 = database.ReadImage(pair.image_id2);
    const Image* truth1 = truth_->FindImageWithName(image1.name);
    const Image* truth2 = truth_->FindImageWithName(image2.name);
    ASSERT_NE(truth1, nullptr);
    ASSERT_NE(truth2, nullptr);
    const std::vector<Eigen::Vector2d> keypoints1 =
        KeypointPositions(database.ReadKeypoints(pair.image_id1));
    const std::vector<Eigen::Vector2d> keypoints2 =
        KeypointPositions(database.ReadKeypoints(pair.image_id2));
    const std::vector<FeatureMatch> inliers = FromMatchMatrix(
        database.ReadTwoViewGeometry(pair.image_id1, pair.image_id2).inlier_matches);
    const std::vector<FeatureMatch> explained =
        FilterMatchesByEpipolarError(camera, truth1->cam_from_world, keypoints1, camera,
                                     truth2->cam_from_world, keypoints2, inliers, 4.0);
    EXPECT_GE(explained.size(), 0.97 * inliers.size()) << image1.name << " " << image2.name;

    GuidedMatchingOptions options;
    options.max_epipolar_error = 4.0;
    const std::vector<FeatureMatch> guided = MatchEpipolarGuided(
        camera, truth1->cam_from_world, keypoints1, database.ReadDescriptors(pair.image_id1),
        camera, truth2->cam_from_world, keypoints2, database.ReadDescriptors(pair.image_id2),
        options);
    const double found =
        static_cast<double>(CountShared(ToSet(inliers), ToSet(guided))) / inliers.size();
    EXPECT_GE(found, 0.95) << image1.name << " " << image2.name;
    EXPECT_GE(guided.size(), inliers.size());
    ++num_pairs;
  }
  EXPECT_GE(num_pairs, 3);
}

}  // namespace
}  // namespace anchorloc
