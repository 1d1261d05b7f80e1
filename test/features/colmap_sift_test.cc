// Our SIFT extraction (features/sift_extraction) against the real colmap 3.8
// CPU feature_extractor on rendered frames: colmap's keypoints found by ours
// at the same place (within 0.05 px) and orientation (0.01 rad), and their
// descriptors' distance, with colmap's defaults, a smaller feature budget
// from the first octave, and a downscaled image. Seen: the same keypoints,
// all of them, at the same places and scales (float-exact but for the
// downscaled frames' 2e-7 relative scale), and the same descriptors but 1 to
// 3 a frame within a pixel of the image's bottom edge, whose colmap
// descriptors change from one colmap run to the next (L2 distances up to
// 570 seen).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "features/sift_extraction.h"
#include "image/png_io.h"
#include "scene/database.h"
#include "support/test_support.h"
#include "synthetic/test_scene.h"

namespace anchorloc {
namespace {

// How well our features reproduce colmap's.
struct Agreement {
  size_t num_colmap = 0, num_ours = 0;
  size_t num_matched = 0;    // colmap keypoints with one of ours within 0.05 px, 0.01 rad
  size_t num_identical = 0;  // of those, with the same descriptor bytes
  std::vector<double> descriptor_distances;  // L2 of the bytes, matched pairs
  double max_scale_error = 0.0;              // relative, matched pairs
};

double Orientation(const FeatureKeypoints& keypoints, Eigen::Index i) {
  return std::atan2(keypoints.affine(i, 2), keypoints.affine(i, 0));
}

Agreement Compare(const FeatureKeypoints& colmap_keypoints,
                  const FeatureDescriptors& colmap_descriptors, const SiftFeatures& ours) {
  Agreement agreement;
  agreement.num_colmap = colmap_keypoints.size();
  agreement.num_ours = ours.keypoints.size();
  for (Eigen::Index i = 0; i < colmap_keypoints.xy.rows(); ++i) {
    Eigen::Index best = -1;
    double best_distance = 0.0;
    for (Eigen::Index j = 0; j < ours.keypoints.xy.rows(); ++j) {
      if ((ours.keypoints.xy.row(j) - colmap_keypoints.xy.row(i)).norm() > 0.05f) continue;
      double angle = std::abs(Orientation(ours.keypoints, j) - Orientation(colmap_keypoints, i));
      angle = std::min(angle, 2.0 * M_PI - angle);
      if (angle > 0.01) continue;
      const double distance =
          (ours.descriptors.row(j).cast<double>() - colmap_descriptors.row(i).cast<double>())
              .norm();
      if (best < 0 || distance < best_distance) {
        best = j;
        best_distance = distance;
      }
    }
    if (best < 0) continue;
    ++agreement.num_matched;
    agreement.num_identical += best_distance == 0.0;
    agreement.descriptor_distances.push_back(best_distance);
    const double scale = colmap_keypoints.affine.row(i).head<2>().norm();
    agreement.max_scale_error =
        std::max(agreement.max_scale_error,
                 std::abs(ours.keypoints.affine.row(best).head<2>().norm() - scale) / scale);
  }
  std::sort(agreement.descriptor_distances.begin(), agreement.descriptor_distances.end());
  return agreement;
}

class ColmapSiftTest : public ::testing::Test {
 protected:
  // Renders 3 frames (640 x 480) once.
  static void SetUpTestSuite() {
    dir_ = new test::TempDir("colmap_sift");
    TestSceneOptions options;
    options.num_frames = 3;
    options.width = 640;
    options.height = 480;
    RenderTestScene(options, dir_->path());
  }
  static void TearDownTestSuite() { delete dir_; }

  // colmap's CPU extraction of the frames with `arguments` into a new
  // database NAME.db, compared frame by frame with ours under `options`.
  static std::vector<Agreement> Run(const std::string& name, const std::string& arguments,
                                    const SiftExtractionOptions& options) {
    const std::filesystem::path database_path = *dir_ / (name + ".db");
    const test::CommandResult result = test::RunColmap(
        "feature_extractor --database_path " + test::ShellQuote(database_path.string()) +
        " --image_path " + test::ShellQuote((*dir_ / "images").string()) +
        " --ImageReader.single_camera 1 --SiftExtraction.use_gpu 0"
        " --SiftExtraction.num_threads 2 " +
        arguments);
    EXPECT_EQ(result.exit_code, 0) << result.output;
    std::vector<Agreement> agreements;
    const Database database(database_path);
    for (const DatabaseImage& image : database.ReadAllImages()) {
      const SiftFeatures ours = ExtractSift(ReadPng(*dir_ / "images" / image.name), options);
      agreements.push_back(Compare(database.ReadKeypoints(image.image_id),
                                   database.ReadDescriptors(image.image_id), ours));
      const Agreement& a = agreements.back();
      std::cout << name << " " << image.name << ": colmap " << a.num_colmap << ", ours "
                << a.num_ours << ", matched " << a.num_matched << ", identical descriptors "
                << a.num_identical << ", largest descriptor distance "
                << (a.descriptor_distances.empty() ? -1.0 : a.descriptor_distances.back())
                << ", scale error max " << a.max_scale_error << std::endl;
    }
    EXPECT_EQ(agreements.size(), 3u);
    return agreements;
  }

  static test::TempDir* dir_;
};

test::TempDir* ColmapSiftTest::dir_ = nullptr;

void ExpectAgreement(const std::vector<Agreement>& agreements) {
  for (const Agreement& a : agreements) {
    ASSERT_GT(a.num_colmap, 100u);
    EXPECT_GE(a.num_matched, 0.995 * a.num_colmap);
    EXPECT_NEAR(static_cast<double>(a.num_ours), static_cast<double>(a.num_colmap),
                0.005 * a.num_colmap);
    EXPECT_GE(a.num_identical, 0.995 * a.num_matched);
    ASSERT_FALSE(a.descriptor_distances.empty());
    EXPECT_EQ(a.descriptor_distances[a.descriptor_distances.size() / 2], 0.0);
    EXPECT_LT(a.max_scale_error, 1e-5);
  }
}

TEST_F(ColmapSiftTest, DefaultsReproduceColmapsFeatures) {
  ExpectAgreement(Run("defaults", "", {}));
}

TEST_F(ColmapSiftTest, FewerFeaturesFromTheFirstOctaveReproduceColmapsFeatures) {
  SiftExtractionOptions options;
  options.max_num_features = 500;
  options.first_octave = 0;
  ExpectAgreement(Run(
      "budget", "--SiftExtraction.max_num_features 500 --SiftExtraction.first_octave 0", options));
}

TEST_F(ColmapSiftTest, DownscaledImagesReproduceColmapsFeatures) {
  SiftExtractionOptions options;
  options.max_image_size = 400;
  ExpectAgreement(Run("downscaled", "--SiftExtraction.max_image_size 400", options));
}

}  // namespace
}  // namespace anchorloc
