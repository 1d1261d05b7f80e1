#include "scene/database.h"

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {

namespace fs = std::filesystem;
using test::HashFile;
using test::RunColmap;
using test::RunCommand;
using test::ShellQuote;
using test::TempDir;

// Runs a query with the sqlite3 CLI and returns its trimmed output.
std::string Sql(const fs::path& database, const std::string& query) {
  const test::CommandResult result =
      RunCommand("sqlite3 " + ShellQuote(database.string()) + " " + ShellQuote(query));
  EXPECT_EQ(result.exit_code, 0) << query << "\n" << result.output;
  std::string output = result.output;
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  return output;
}

// An empty COLMAP 3.8 database written by the real colmap binary.
void CreateColmapDatabase(const fs::path& path) {
  const test::CommandResult result =
      RunColmap("database_creator --database_path " + ShellQuote(path.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  ASSERT_TRUE(fs::exists(path));
}

// Error message of `function`, or "" if it does not throw anchorloc::Error.
template <typename Function>
std::string ErrorOf(Function function) {
  try {
    function();
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

TEST(PairId, MatchesColmapConvention) {
  EXPECT_EQ(kMaxNumImages, 2147483647u);
  EXPECT_EQ(ImagePairToPairId(1, 2), 2147483647ull + 2);
  EXPECT_EQ(ImagePairToPairId(2, 1), ImagePairToPairId(1, 2));
  EXPECT_EQ(ImagePairToPairId(7, 123456), 7ull * 2147483647ull + 123456);
  EXPECT_EQ(PairIdToImagePair(ImagePairToPairId(123456, 7)), std::make_pair(7u, 123456u));
  const image_t kLargest = 2147483646;
  EXPECT_EQ(PairIdToImagePair(ImagePairToPairId(kLargest, kLargest - 1)),
            std::make_pair(kLargest - 1, kLargest));
  EXPECT_TRUE(SwapImagePair(2, 1));
  EXPECT_FALSE(SwapImagePair(1, 2));
  EXPECT_FALSE(SwapImagePair(3, 3));
}

// ---------------------------------------------------------------------------
// Synthetic content written by our code.

Camera MakeCamera(camera_t camera_id) {
  Camera camera;
  camera.camera_id = camera_id;
  camera.model_id = CameraModelId::kSimpleRadial;
  camera.width = 640;
  camera.height = 480;
  camera.params = {500.25, 320.5, 240.125, -0.0123};
  camera.has_prior_focal_length = true;
  return camera;
}

FeatureKeypoints MakeKeypoints(int num, bool affine, uint32_t seed) {
  std::mt19937 rng(seed);
  FeatureKeypoints keypoints;
  keypoints.xy.resize(num, 2);
  if (affine) keypoints.affine.resize(num, 4);
  for (int i = 0; i < num; ++i) {
    keypoints.xy.row(i) << (rng() % 64000) / 100.0f, (rng() % 48000) / 100.0f;
    if (affine) keypoints.affine.row(i) << 1.5f, -0.25f, 0.25f, 1.5f + i * 0.01f;
  }
  return keypoints;
}

FeatureDescriptors MakeDescriptors(int num, uint32_t seed) {
  std::mt19937 rng(seed);
  FeatureDescriptors descriptors(num, 128);
  for (int i = 0; i < descriptors.size(); ++i) descriptors.data()[i] = rng() % 256;
  return descriptors;
}

FeatureMatches MakeMatches(int num) {
  FeatureMatches matches(num, 2);
  for (int i = 0; i < num; ++i) matches.row(i) << i, (3 * i + 1) % 50;
  return matches;
}

TwoViewGeometry MakeTwoViewGeometry() {
  TwoViewGeometry geometry;
  geometry.config = TwoViewGeometryConfig::kCalibrated;
  geometry.inlier_matches = MakeMatches(20);
  Eigen::Matrix3d F;
  F << 1, 2, 3, 4, 5, 6, 7, 8, 10;  // asymmetric, so a transpose is visible
  geometry.F = F;
  geometry.E = 2 * F;
  Eigen::Matrix3d H;
  H << 1, 0.1, 30, -0.05, 1, -4, 0.0001, 0, 1;
  geometry.H = H;
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized();
  geometry.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  geometry.tvec = Eigen::Vector3d(0.5, -1.0, 2.0);
  return geometry;
}

// Writes two cameras, three images and their features and matches.
void WriteSyntheticContent(Database* database) {
  DatabaseTransaction transaction(database);
  EXPECT_EQ(database->WriteCamera(MakeCamera(1)), 1u);
  Camera pinhole = MakeCamera(5);
  pinhole.model_id = CameraModelId::kPinhole;
  pinhole.params = {400, 410, 320, 240};
  pinhole.has_prior_focal_length = false;
  EXPECT_EQ(database->WriteCamera(pinhole, /*use_camera_id=*/true), 5u);

  DatabaseImage image1;
  image1.name = "frames/000001.png";
  image1.camera_id = 1;
  image1.prior_qvec = Eigen::Vector4d(0.5, 0.5, -0.5, 0.5);
  image1.prior_tvec = Eigen::Vector3d(1.25, -2.5, 3.75);
  EXPECT_EQ(database->WriteImage(image1), 1u);
  DatabaseImage image2;
  image2.name = "frames/000002.png";
  image2.camera_id = 1;
  EXPECT_EQ(database->WriteImage(image2), 2u);
  DatabaseImage image3;
  image3.image_id = 9;
  image3.name = "other.jpg";
  image3.camera_id = 5;
  image3.prior_tvec = Eigen::Vector3d(7, 8, 9);
  EXPECT_EQ(database->WriteImage(image3, /*use_image_id=*/true), 9u);

  database->WriteKeypoints(1, MakeKeypoints(50, /*affine=*/true, 1));
  database->WriteKeypoints(2, MakeKeypoints(60, /*affine=*/false, 2));
  database->WriteKeypoints(9, FeatureKeypoints());
  database->WriteDescriptors(1, MakeDescriptors(50, 3));
  database->WriteDescriptors(2, MakeDescriptors(60, 4));
  database->WriteMatches(1, 2, MakeMatches(40));
  // Asked as (9, 2): stored for (2, 9) with the columns swapped.
  database->WriteMatches(9, 2, MakeMatches(10));
  database->WriteTwoViewGeometry(1, 2, MakeTwoViewGeometry());
  TwoViewGeometry degenerate;
  degenerate.config = TwoViewGeometryConfig::kDegenerate;
  database->WriteTwoViewGeometry(2, 9, degenerate);
}

void ExpectSyntheticContent(const Database& database) {
  ASSERT_EQ(database.NumCameras(), 2u);
  const Camera camera = database.ReadCamera(1);
  EXPECT_EQ(camera.model_id, CameraModelId::kSimpleRadial);
  EXPECT_EQ(camera.width, 640u);
  EXPECT_EQ(camera.height, 480u);
  EXPECT_EQ(camera.params, MakeCamera(1).params);  // bit-exact doubles
  EXPECT_TRUE(camera.has_prior_focal_length);
  const std::vector<Camera> cameras = database.ReadAllCameras();
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras[1].camera_id, 5u);
  EXPECT_EQ(cameras[1].model_id, CameraModelId::kPinhole);
  EXPECT_FALSE(cameras[1].has_prior_focal_length);

  EXPECT_EQ(database.ReadAllImageIds(), (std::vector<image_t>{1, 2, 9}));
  const DatabaseImage image1 = database.ReadImage(1);
  EXPECT_EQ(image1.name, "frames/000001.png");
  EXPECT_EQ(image1.camera_id, 1u);
  ASSERT_TRUE(image1.prior_qvec && image1.prior_tvec);
  EXPECT_EQ(*image1.prior_qvec, Eigen::Vector4d(0.5, 0.5, -0.5, 0.5));
  EXPECT_EQ(*image1.prior_tvec, Eigen::Vector3d(1.25, -2.5, 3.75));
  ASSERT_TRUE(image1.PriorCamFromWorld().has_value());
  EXPECT_NEAR(image1.PriorCamFromWorld()->rotation.w(), 0.5, 1e-15);
  const DatabaseImage image2 = database.ReadImage(2);
  EXPECT_FALSE(image2.prior_qvec || image2.prior_tvec);
  EXPECT_FALSE(image2.PriorCamFromWorld().has_value());
  const std::optional<DatabaseImage> image9 = database.ReadImageWithName("other.jpg");
  ASSERT_TRUE(image9.has_value());
  EXPECT_EQ(image9->image_id, 9u);
  EXPECT_EQ(image9->camera_id, 5u);
  EXPECT_FALSE(image9->prior_qvec.has_value());
  EXPECT_EQ(image9->prior_tvec, Eigen::Vector3d(7, 8, 9));
  EXPECT_FALSE(database.ReadImageWithName("missing.png").has_value());
  EXPECT_EQ(database.ReadAllImages().size(), 3u);

  const FeatureKeypoints keypoints1 = database.ReadKeypoints(1);
  EXPECT_EQ(keypoints1.xy, MakeKeypoints(50, true, 1).xy);
  EXPECT_EQ(keypoints1.affine, MakeKeypoints(50, true, 1).affine);
  const FeatureKeypoints keypoints2 = database.ReadKeypoints(2);
  EXPECT_EQ(keypoints2.xy, MakeKeypoints(60, false, 2).xy);
  EXPECT_FALSE(keypoints2.HasAffineShape());
  EXPECT_EQ(database.NumKeypoints(1), 50u);
  EXPECT_EQ(database.NumKeypoints(9), 0u);
  EXPECT_TRUE(database.ExistsKeypoints(9));
  EXPECT_FALSE(database.ExistsKeypoints(3));
  EXPECT_EQ(database.ReadKeypoints(3).size(), 0u);
  EXPECT_EQ(database.ReadDescriptors(1), MakeDescriptors(50, 3));
  EXPECT_EQ(database.ReadDescriptors(2), MakeDescriptors(60, 4));
  EXPECT_EQ(database.NumDescriptors(2), 60u);
  EXPECT_FALSE(database.ExistsDescriptors(9));

  EXPECT_EQ(database.ReadMatches(1, 2), MakeMatches(40));
  FeatureMatches swapped = MakeMatches(40);
  swapped.col(0).swap(swapped.col(1));
  EXPECT_EQ(database.ReadMatches(2, 1), swapped);
  EXPECT_EQ(database.ReadMatches(9, 2), MakeMatches(10));
  EXPECT_EQ(database.NumMatches(2, 9), 10u);
  EXPECT_EQ(database.NumMatches(1, 9), 0u);
  EXPECT_EQ(database.ReadMatches(1, 9).rows(), 0);
  EXPECT_EQ(database.NumMatchedImagePairs(), 2u);

  const TwoViewGeometry truth = MakeTwoViewGeometry();
  const TwoViewGeometry geometry = database.ReadTwoViewGeometry(1, 2);
  EXPECT_EQ(geometry.config, TwoViewGeometryConfig::kCalibrated);
  EXPECT_EQ(geometry.inlier_matches, truth.inlier_matches);
  EXPECT_EQ(geometry.F, truth.F);
  EXPECT_EQ(geometry.E, truth.E);
  EXPECT_EQ(geometry.H, truth.H);
  EXPECT_EQ(geometry.qvec, truth.qvec);
  EXPECT_EQ(geometry.tvec, truth.tvec);
  const TwoViewGeometry degenerate = database.ReadTwoViewGeometry(9, 2);
  EXPECT_EQ(degenerate.config, TwoViewGeometryConfig::kDegenerate);
  EXPECT_EQ(degenerate.inlier_matches.rows(), 0);
  EXPECT_FALSE(degenerate.F || degenerate.E || degenerate.H || degenerate.qvec ||
               degenerate.tvec);
  EXPECT_EQ(database.NumInlierMatches(2, 1), 20u);
  EXPECT_EQ(database.NumVerifiedImagePairs(), 2u);
  const std::vector<ImagePairCount> verified = database.ReadVerifiedImagePairs();
  ASSERT_EQ(verified.size(), 1u);  // the degenerate pair has no inliers
  EXPECT_EQ(verified[0].pair_id, ImagePairToPairId(1, 2));
  EXPECT_EQ(verified[0].image_id1, 1u);
  EXPECT_EQ(verified[0].image_id2, 2u);
  EXPECT_EQ(verified[0].count, 20u);
  EXPECT_EQ(database.ReadMatchedImagePairs().size(), 2u);
}

TEST(Database, WritesIntoColmapSchemaAndReadsBack) {
  TempDir dir("db_roundtrip");
  const fs::path path = dir / "database.db";
  CreateColmapDatabase(path);
  {
    Database database = Database::Open(path, Database::Mode::kReadWrite);
    EXPECT_FALSE(database.IsReadOnly());
    WriteSyntheticContent(&database);
  }
  // What the sqlite3 CLI sees is COLMAP's layout.
  EXPECT_EQ(Sql(path, "SELECT rows, cols, length(data) FROM keypoints WHERE image_id=1"),
            "50|6|1200");
  EXPECT_EQ(Sql(path, "SELECT rows, cols, length(data) FROM keypoints WHERE image_id=2"),
            "60|2|480");
  EXPECT_EQ(Sql(path, "SELECT rows, cols FROM descriptors WHERE image_id=2"), "60|128");
  EXPECT_EQ(Sql(path, "SELECT pair_id FROM matches ORDER BY pair_id"),
            std::to_string(ImagePairToPairId(1, 2)) + "\n" +
                std::to_string(ImagePairToPairId(2, 9)));
  EXPECT_EQ(Sql(path, "SELECT prior_qw IS NULL, prior_tx FROM images WHERE image_id=9"),
            "1|7.0");
  // Row-major F on disk: the second stored double is F(0, 1) = 2.
  EXPECT_EQ(Sql(path, "SELECT hex(substr(F, 9, 8)) FROM two_view_geometries WHERE rows > 0"),
            "0000000000000040");

  const Database database = Database::Open(path);
  EXPECT_TRUE(database.IsReadOnly());
  ExpectSyntheticContent(database);
}

}  // namespace
}  // namespace anchorloc
