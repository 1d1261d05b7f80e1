#include "scene/database.h"

#include <algorithm>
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
  EXPECT_FALSE(degenerate.F || degenerate.E || degenerate.H || degenerate.qvec || degenerate.tvec);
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
  EXPECT_EQ(
      Sql(path, "SELECT pair_id FROM matches ORDER BY pair_id"),
      std::to_string(ImagePairToPairId(1, 2)) + "\n" + std::to_string(ImagePairToPairId(2, 9)));
  EXPECT_EQ(Sql(path, "SELECT prior_qw IS NULL, prior_tx FROM images WHERE image_id=9"), "1|7.0");
  // Row-major F on disk: the second stored double is F(0, 1) = 2.
  EXPECT_EQ(Sql(path, "SELECT hex(substr(F, 9, 8)) FROM two_view_geometries WHERE rows > 0"),
            "0000000000000040");

  const Database database = Database::Open(path);
  EXPECT_TRUE(database.IsReadOnly());
  ExpectSyntheticContent(database);
}

TEST(Database, CreatesColmapSchemaThatColmapReads) {
  TempDir dir("db_schema");
  const fs::path ours = dir / "ours.db";
  const fs::path reference = dir / "colmap.db";
  CreateColmapDatabase(reference);
  {
    Database database(ours, Database::Mode::kReadWrite);
    WriteSyntheticContent(&database);
  }
  for (const char* table :
       {"cameras", "images", "keypoints", "descriptors", "matches", "two_view_geometries"}) {
    const std::string query = std::string("PRAGMA table_info(") + table + ")";
    EXPECT_EQ(Sql(ours, query), Sql(reference, query)) << table;
    const std::string indices = std::string("PRAGMA index_list(") + table + ")";
    EXPECT_EQ(Sql(ours, indices), Sql(reference, indices)) << table;
  }
  EXPECT_EQ(Sql(ours, "PRAGMA user_version"), "3800");
  EXPECT_EQ(Sql(ours, "PRAGMA foreign_key_list(keypoints)"),
            Sql(reference, "PRAGMA foreign_key_list(keypoints)"));

  // colmap reads every table of our file through its own Database class.
  const fs::path merged = dir / "merged.db";
  const test::CommandResult result = RunColmap(
      "database_merger --database_path1 " + ShellQuote(ours.string()) + " --database_path2 " +
      ShellQuote(reference.string()) + " --merged_database_path " + ShellQuote(merged.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;

  // The merger renumbers: cameras 1, 5 -> 1, 2 and images 1, 2, 9 -> 1, 2, 3.
  const Database database(merged);
  ASSERT_EQ(database.NumImages(), 3u);
  EXPECT_EQ(database.ReadCamera(1).params, MakeCamera(1).params);
  EXPECT_EQ(database.ReadCamera(2).model_id, CameraModelId::kPinhole);
  EXPECT_EQ(database.ReadImage(1).prior_tvec, Eigen::Vector3d(1.25, -2.5, 3.75));
  EXPECT_EQ(database.ReadImage(1).prior_qvec, Eigen::Vector4d(0.5, 0.5, -0.5, 0.5));
  EXPECT_FALSE(database.ReadImage(2).prior_qvec.has_value());
  EXPECT_EQ(database.ReadImageWithName("other.jpg")->image_id, 3u);
  EXPECT_EQ(database.ReadImage(3).camera_id, 2u);
  EXPECT_EQ(database.ReadKeypoints(1).xy, MakeKeypoints(50, true, 1).xy);
  EXPECT_EQ(database.ReadKeypoints(1).affine, MakeKeypoints(50, true, 1).affine);
  // colmap gives 2-column keypoints the identity shape and stores 6 columns.
  const FeatureKeypoints keypoints2 = database.ReadKeypoints(2);
  EXPECT_EQ(keypoints2.xy, MakeKeypoints(60, false, 2).xy);
  ASSERT_TRUE(keypoints2.HasAffineShape());
  EXPECT_EQ(keypoints2.affine.row(7), Eigen::RowVector4f(1, 0, 0, 1));
  EXPECT_EQ(database.ReadDescriptors(2), MakeDescriptors(60, 4));
  EXPECT_EQ(database.ReadMatches(1, 2), MakeMatches(40));
  EXPECT_EQ(database.ReadMatches(3, 2), MakeMatches(10));
  const TwoViewGeometry truth = MakeTwoViewGeometry();
  const TwoViewGeometry geometry = database.ReadTwoViewGeometry(1, 2);
  EXPECT_EQ(geometry.config, truth.config);
  EXPECT_EQ(geometry.inlier_matches, truth.inlier_matches);
  EXPECT_EQ(geometry.F, truth.F);  // colmap's transposes cancel: bit-exact
  EXPECT_EQ(geometry.E, truth.E);
  EXPECT_EQ(geometry.H, truth.H);
  EXPECT_EQ(geometry.qvec, truth.qvec);
  EXPECT_EQ(geometry.tvec, truth.tvec);
}

// ---------------------------------------------------------------------------
// Real colmap feature extraction and matching on rendered images.

// A grey texture of random blurred discs and boxes (fixed seed, raw mt19937
// output so the image is the same on every platform).
std::vector<uint8_t> RenderTexture(int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<float> pixels(static_cast<size_t>(width) * height, 128.0f);
  for (int shape = 0; shape < 400; ++shape) {
    const int cx = rng() % width;
    const int cy = rng() % height;
    const int radius = 3 + rng() % 14;
    const float value = static_cast<float>(rng() % 256);
    const bool disc = rng() % 2 == 0;
    for (int y = std::max(0, cy - radius); y < std::min(height, cy + radius); ++y) {
      for (int x = std::max(0, cx - radius); x < std::min(width, cx + radius); ++x) {
        if (disc && (x - cx) * (x - cx) + (y - cy) * (y - cy) > radius * radius) continue;
        pixels[y * width + x] = value;
      }
    }
  }
  // Two 3x3 box blurs soften the edges so SIFT sees stable blobs.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<float> blurred = pixels;
    for (int y = 1; y + 1 < height; ++y) {
      for (int x = 1; x + 1 < width; ++x) {
        float sum = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) sum += pixels[(y + dy) * width + x + dx];
        }
        blurred[y * width + x] = sum / 9.0f;
      }
    }
    pixels.swap(blurred);
  }
  std::vector<uint8_t> bytes(pixels.size());
  for (size_t i = 0; i < pixels.size(); ++i) bytes[i] = static_cast<uint8_t>(pixels[i]);
  return bytes;
}

// Writes the window [x0, x0 + width) x [0, height) of a texture as binary PGM.
void WritePgmCrop(const fs::path& path, const std::vector<uint8_t>& texture, int texture_width,
                  int x0, int width, int height) {
  std::ofstream file(path, std::ios::binary);
  file << "P5\n" << width << " " << height << "\n255\n";
  for (int y = 0; y < height; ++y) {
    file.write(reinterpret_cast<const char*>(texture.data() + y * texture_width + x0), width);
  }
  ASSERT_TRUE(file.good()) << path;
}

// Three 320x240 views of one texture shifted by kShift pixels each: image k
// sees texture column x at image column x - k * kShift.
constexpr int kTextureWidth = 480;
constexpr int kImageWidth = 320;
constexpr int kImageHeight = 240;
constexpr int kShift = 60;

class ColmapDatabaseTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("db_colmap");
    const fs::path images = *dir_ / "images";
    fs::create_directories(images);
    const std::vector<uint8_t> texture = RenderTexture(kTextureWidth, kImageHeight, 7);
    for (int k = 0; k < 3; ++k) {
      WritePgmCrop(images / ("view" + std::to_string(k) + ".pgm"), texture, kTextureWidth,
                   k * kShift, kImageWidth, kImageHeight);
    }
    database_path_ = new fs::path(*dir_ / "database.db");
    const std::string db = ShellQuote(database_path_->string());
    test::CommandResult result = RunColmap(
        "feature_extractor --database_path " + db + " --image_path " + ShellQuote(images.string()) +
        " --ImageReader.single_camera 1 --SiftExtraction.use_gpu 0"
        " --SiftExtraction.num_threads 2");
    ASSERT_EQ(result.exit_code, 0) << result.output;
    result = RunColmap("exhaustive_matcher --database_path " + db +
                       " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2");
    ASSERT_EQ(result.exit_code, 0) << result.output;
  }
  static void TearDownTestSuite() {
    delete database_path_;
    delete dir_;
  }

  static TempDir* dir_;
  static fs::path* database_path_;
};
TempDir* ColmapDatabaseTest::dir_ = nullptr;
fs::path* ColmapDatabaseTest::database_path_ = nullptr;

TEST_F(ColmapDatabaseTest, CountsEqualWhatSqliteReports) {
  const fs::path& path = *database_path_;
  const Database database(path);
  const std::vector<image_t> image_ids = database.ReadAllImageIds();
  ASSERT_EQ(image_ids, (std::vector<image_t>{1, 2, 3}));
  EXPECT_EQ(std::to_string(database.NumCameras()), Sql(path, "SELECT COUNT(*) FROM cameras"));
  for (const image_t image_id : image_ids) {
    const std::string id = std::to_string(image_id);
    const std::string rows = Sql(path, "SELECT rows FROM keypoints WHERE image_id=" + id);
    const FeatureKeypoints keypoints = database.ReadKeypoints(image_id);
    EXPECT_EQ(std::to_string(database.NumKeypoints(image_id)), rows);
    EXPECT_EQ(std::to_string(keypoints.size()), rows);
    EXPECT_GT(keypoints.size(), 100u) << "too few SIFT features to test anything";
    EXPECT_TRUE(keypoints.HasAffineShape());  // colmap 3.8 stores 6 columns
    EXPECT_GE(keypoints.xy.minCoeff(), 0.0f);
    EXPECT_LE(keypoints.xy.col(0).maxCoeff(), kImageWidth);
    const FeatureDescriptors descriptors = database.ReadDescriptors(image_id);
    EXPECT_EQ(std::to_string(descriptors.rows()),
              Sql(path, "SELECT rows FROM descriptors WHERE image_id=" + id));
    EXPECT_EQ(descriptors.cols(), 128);
    // colmap stores L1-root-normalized SIFT scaled to uint8: not all zero.
    EXPECT_GT(descriptors.cast<int>().sum(), 0);
  }
  for (size_t i = 0; i < image_ids.size(); ++i) {
    for (size_t j = i + 1; j < image_ids.size(); ++j) {
      const std::string pair = std::to_string(ImagePairToPairId(image_ids[i], image_ids[j]));
      EXPECT_EQ(std::to_string(database.NumMatches(image_ids[i], image_ids[j])),
                Sql(path, "SELECT rows FROM matches WHERE pair_id=" + pair));
      EXPECT_EQ(std::to_string(database.ReadMatches(image_ids[j], image_ids[i]).rows()),
                Sql(path, "SELECT rows FROM matches WHERE pair_id=" + pair));
      EXPECT_EQ(std::to_string(
                    database.ReadTwoViewGeometry(image_ids[i], image_ids[j]).inlier_matches.rows()),
                Sql(path, "SELECT rows FROM two_view_geometries WHERE pair_id=" + pair));
    }
  }
  std::ostringstream verified;
  for (const ImagePairCount& pair : database.ReadVerifiedImagePairs()) {
    verified << pair.pair_id << "|" << pair.count << "\n";
  }
  std::string listed = verified.str();
  if (!listed.empty()) listed.pop_back();
  EXPECT_EQ(listed, Sql(path, "SELECT pair_id, rows FROM two_view_geometries WHERE rows > 0"));
  EXPECT_FALSE(listed.empty());
}

// Transfer error |x2 - H x1| in pixels of each inlier match.
std::vector<double> HomographyErrors(const Eigen::Matrix3d& H, const FeatureKeypoints& keypoints1,
                                     const FeatureKeypoints& keypoints2,
                                     const FeatureMatches& matches) {
  std::vector<double> errors;
  for (int i = 0; i < matches.rows(); ++i) {
    const Eigen::Vector2d x1 = keypoints1.xy.row(matches(i, 0)).transpose().cast<double>();
    const Eigen::Vector2d x2 = keypoints2.xy.row(matches(i, 1)).transpose().cast<double>();
    errors.push_back((x2 - (H * x1.homogeneous()).hnormalized()).norm());
  }
  return errors;
}

// Sampson distance in pixels of each inlier match to x2^T F x1 = 0.
std::vector<double> SampsonErrors(const Eigen::Matrix3d& F, const FeatureKeypoints& keypoints1,
                                  const FeatureKeypoints& keypoints2,
                                  const FeatureMatches& matches) {
  std::vector<double> errors;
  for (int i = 0; i < matches.rows(); ++i) {
    const Eigen::Vector3d x1 =
        keypoints1.xy.row(matches(i, 0)).transpose().cast<double>().homogeneous();
    const Eigen::Vector3d x2 =
        keypoints2.xy.row(matches(i, 1)).transpose().cast<double>().homogeneous();
    const Eigen::Vector3d Fx1 = F * x1;
    const Eigen::Vector3d Ftx2 = F.transpose() * x2;
    const double denominator = Fx1.head<2>().squaredNorm() + Ftx2.head<2>().squaredNorm();
    errors.push_back(std::abs(x2.dot(Fx1)) / std::sqrt(denominator));
  }
  return errors;
}

double MaxOf(const std::vector<double>& values) {
  return values.empty() ? 0.0 : *std::max_element(values.begin(), values.end());
}

// Fraction of values below `threshold`.
double Fraction(const std::vector<double>& values, double threshold) {
  const auto below = std::count_if(values.begin(), values.end(),
                                   [threshold](double value) { return value < threshold; });
  return values.empty() ? 0.0 : static_cast<double>(below) / values.size();
}

int ViewIndex(const Database& database, image_t image_id) {
  const std::string name = database.ReadImage(image_id).name;
  EXPECT_EQ(name.substr(0, 4), "view") << name;
  return name.size() > 4 ? name[4] - '0' : -1;
}

TEST_F(ColmapDatabaseTest, TwoViewGeometryIsOrientedAsAsked) {
  const Database database(*database_path_);
  for (const ImagePairCount& pair : database.ReadVerifiedImagePairs()) {
    const FeatureKeypoints keypoints1 = database.ReadKeypoints(pair.image_id1);
    const FeatureKeypoints keypoints2 = database.ReadKeypoints(pair.image_id2);
    const TwoViewGeometry forward = database.ReadTwoViewGeometry(pair.image_id1, pair.image_id2);
    const TwoViewGeometry backward = database.ReadTwoViewGeometry(pair.image_id2, pair.image_id1);
    ASSERT_TRUE(forward.H && forward.F && backward.H && backward.F);
    // View k is the texture shifted left by k * kShift (colmap numbers the
    // files in directory order, so take k from the name "view<k>.pgm").
    const double shift =
        (ViewIndex(database, pair.image_id2) - ViewIndex(database, pair.image_id1)) * kShift;
    EXPECT_NEAR((*forward.H)(0, 2) / (*forward.H)(2, 2), -shift, 1.0);
    EXPECT_NEAR((*backward.H)(0, 2) / (*backward.H)(2, 2), shift, 1.0);
    const std::vector<double> h_forward =
        HomographyErrors(*forward.H, keypoints1, keypoints2, forward.inlier_matches);
    const std::vector<double> h_backward =
        HomographyErrors(*backward.H, keypoints2, keypoints1, backward.inlier_matches);
    const std::vector<double> f_forward =
        SampsonErrors(*forward.F, keypoints1, keypoints2, forward.inlier_matches);
    const std::vector<double> f_backward =
        SampsonErrors(*backward.F, keypoints2, keypoints1, backward.inlier_matches);
    // colmap's RANSAC threshold is 4 px; these views are exact shifts, so the
    // F inliers sit well below 1 px and almost all of them fit H within 4 px.
    EXPECT_LT(MaxOf(f_forward), 1.0);
    EXPECT_LT(MaxOf(f_backward), 1.0);
    EXPECT_GE(Fraction(h_forward, 4.0), 0.95);
    EXPECT_GE(Fraction(h_backward, 4.0), 0.95);
    // The inverted H maps back: H_backward * H_forward ~ identity (up to scale).
    const Eigen::Matrix3d product = *backward.H * *forward.H;
    EXPECT_LT((product / product(2, 2) - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_EQ(backward.inlier_matches.col(0), forward.inlier_matches.col(1));
  }
}

TEST_F(ColmapDatabaseTest, ReadOnlyOpenLeavesFileUntouched) {
  const fs::path& path = *database_path_;
  const uint64_t hash = HashFile(path);
  const auto modified = fs::last_write_time(path);
  {
    Database database(path);
    for (const image_t image_id : database.ReadAllImageIds()) {
      database.ReadKeypoints(image_id);
      database.ReadDescriptors(image_id);
    }
    database.ReadVerifiedImagePairs();
    const std::string error = ErrorOf([&] { database.WriteCamera(MakeCamera(1)); });
    EXPECT_NE(error.find(path.string()), std::string::npos) << error;
    EXPECT_NE(error.find("read-only"), std::string::npos) << error;
    EXPECT_NE(ErrorOf([&] { database.WriteKeypoints(1, FeatureKeypoints()); }), "");
    EXPECT_NE(ErrorOf([&] { database.DeleteMatches(1, 2); }), "");
    EXPECT_EQ(database.NumCameras(), 1u);
  }
  EXPECT_EQ(HashFile(path), hash);
  EXPECT_EQ(fs::last_write_time(path), modified);
  // Not even SQLite's side files appear.
  EXPECT_FALSE(fs::exists(path.string() + "-wal"));
  EXPECT_FALSE(fs::exists(path.string() + "-shm"));
}

TEST(Database, ReadOnlySeesCommittedWritesOfAnOpenWriter) {
  TempDir dir("db_wal");
  const fs::path path = dir / "database.db";
  Database writer(path, Database::Mode::kReadWrite);
  writer.WriteCamera(MakeCamera(1));
  ASSERT_TRUE(fs::exists(path.string() + "-wal"));  // WAL like colmap
  const Database reader(path);
  EXPECT_EQ(reader.NumCameras(), 1u);
  EXPECT_EQ(reader.ReadCamera(1).params, MakeCamera(1).params);
}

// A copy of the real colmap database to corrupt with the sqlite3 CLI.
class CorruptDatabaseTest : public ColmapDatabaseTest {
 protected:
  void SetUp() override {
    path_ = *dir_ /
            (std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".db");
    fs::copy_file(*database_path_, path_, fs::copy_options::overwrite_existing);
  }
  void TearDown() override { fs::remove(path_); }

  // Error message of opening (and optionally reading via `read`) the copy.
  template <typename Function>
  std::string OpenError(Function read) {
    return ErrorOf([&] { read(Database(path_)); });
  }
  void Corrupt(const std::string& query) { Sql(path_, query); }

  fs::path path_;
};

void ExpectMentions(const std::string& error, const std::vector<std::string>& words) {
  ASSERT_FALSE(error.empty()) << "no anchorloc::Error was thrown";
  for (const std::string& word : words) {
    EXPECT_NE(error.find(word), std::string::npos) << "'" << word << "' not in: " << error;
  }
}

TEST(DatabaseErrors, NotSqliteOrMissingFile) {
  TempDir dir("db_errors");
  const fs::path text = dir / "notes.db";
  std::ofstream(text) << "this is not an SQLite file, it is long enough to have a header....\n"
                      << std::string(200, 'x');
  const uint64_t hash = HashFile(text);
  ExpectMentions(ErrorOf([&] { Database database(text); }), {text.string(), "not an SQLite"});
  ExpectMentions(ErrorOf([&] { Database database(text, Database::Mode::kReadWrite); }),
                 {text.string(), "not an SQLite"});
  EXPECT_EQ(HashFile(text), hash);
  const fs::path missing = dir / "missing.db";
  ExpectMentions(ErrorOf([&] { Database database(missing); }), {missing.string(), "no such"});
  EXPECT_FALSE(fs::exists(missing));
}

TEST_F(CorruptDatabaseTest, MissingKeypointsTable) {
  Corrupt("DROP TABLE keypoints");
  ExpectMentions(OpenError([](const Database&) {}), {path_.string(), "keypoints", "missing"});
}

TEST_F(CorruptDatabaseTest, MissingColumn) {
  Corrupt("ALTER TABLE matches DROP COLUMN data");
  ExpectMentions(OpenError([](const Database&) {}), {path_.string(), "matches", "'data'"});
}

TEST_F(CorruptDatabaseTest, KeypointsBlobOfWrongSize) {
  const std::string rows = Sql(path_, "SELECT rows FROM keypoints WHERE image_id=2");
  Corrupt("UPDATE keypoints SET rows = rows + 1 WHERE image_id = 2");
  const size_t expected = (std::stoul(rows) + 1) * 6 * 4;
  ExpectMentions(OpenError([](const Database& database) { database.ReadKeypoints(2); }),
                 {path_.string(), "keypoints of image 2", std::to_string(expected),
                  std::to_string(expected - 24)});
  // The other images still read.
  EXPECT_EQ(OpenError([](const Database& database) { database.ReadKeypoints(1); }), "");
}

TEST_F(CorruptDatabaseTest, OtherBlobsOfWrongSize) {
  Corrupt("UPDATE descriptors SET data = substr(data, 1, 100) WHERE image_id = 3");
  ExpectMentions(OpenError([](const Database& database) { database.ReadDescriptors(3); }),
                 {"descriptors of image 3", "100 bytes"});
  Corrupt("UPDATE keypoints SET cols = 3, rows = 2, data = zeroblob(24) WHERE image_id = 1");
  ExpectMentions(OpenError([](const Database& database) { database.ReadKeypoints(1); }),
                 {"keypoints of image 1", "3 columns"});
  const std::string pair = std::to_string(ImagePairToPairId(1, 2));
  Corrupt("UPDATE matches SET data = substr(data, 1, 12) WHERE pair_id = " + pair);
  ExpectMentions(OpenError([](const Database& database) { database.ReadMatches(2, 1); }),
                 {"matches of pair " + pair, "12 bytes"});
  Corrupt("UPDATE two_view_geometries SET H = zeroblob(64) WHERE pair_id = " + pair);
  ExpectMentions(OpenError([](const Database& database) { database.ReadTwoViewGeometry(1, 2); }),
                 {"two_view_geometries of pair " + pair, "H blob has 64 bytes"});
  Corrupt("UPDATE cameras SET params = zeroblob(8)");
  ExpectMentions(OpenError([](const Database& database) { database.ReadAllCameras(); }),
                 {"camera 1", "8 bytes", "SIMPLE_RADIAL"});
  Corrupt("UPDATE cameras SET model = 99");
  ExpectMentions(OpenError([](const Database& database) { database.ReadCamera(1); }),
                 {"camera 1", "99"});
}

TEST_F(CorruptDatabaseTest, NewerColmapSchemaIsAccepted) {
  // COLMAP >= 3.10 moved priors out of `images` and added rigs, frames, ...
  Corrupt(
      "CREATE TABLE rigs (rig_id INTEGER PRIMARY KEY, ref_sensor_id INTEGER);"
      "CREATE TABLE frames (frame_id INTEGER PRIMARY KEY, rig_id INTEGER);"
      "CREATE TABLE pose_priors (pose_prior_id INTEGER PRIMARY KEY, position BLOB);"
      "ALTER TABLE descriptors ADD COLUMN type INTEGER NOT NULL DEFAULT 0;"
      "ALTER TABLE images DROP COLUMN prior_qw; ALTER TABLE images DROP COLUMN prior_tz;");
  {
    const Database database(path_);
    EXPECT_EQ(database.NumImages(), 3u);
    EXPECT_EQ(database.ReadImage(2).name.substr(0, 4), "view");
    EXPECT_FALSE(database.ReadImage(2).prior_qvec.has_value());
    EXPECT_EQ(database.ReadDescriptors(2).rows(), static_cast<int>(database.NumKeypoints(2)));
  }
  Database database(path_, Database::Mode::kReadWrite);
  DatabaseImage image;
  image.name = "new.pgm";
  image.camera_id = 1;
  EXPECT_EQ(database.WriteImage(image), 4u);
  image.name = "with_prior.pgm";
  image.prior_tvec = Eigen::Vector3d(1, 2, 3);
  ExpectMentions(ErrorOf([&] { database.WriteImage(image); }), {"with_prior.pgm", "prior"});
}

TEST(DatabaseWrites, TransactionsCommitOrRollBack) {
  TempDir dir("db_transaction");
  Database database(dir / "database.db", Database::Mode::kReadWrite);
  {
    DatabaseTransaction transaction(&database);
    database.WriteCamera(MakeCamera(1));
  }
  EXPECT_EQ(database.NumCameras(), 1u);
  try {
    DatabaseTransaction transaction(&database);
    database.WriteCamera(MakeCamera(1));
    database.WriteCamera(MakeCamera(1), /*use_camera_id=*/true);  // id 1 exists: throws
    FAIL() << "duplicate camera id was accepted";
  } catch (const Error& error) {
    ExpectMentions(error.what(), {"camera 1", "UNIQUE"});
  }
  EXPECT_EQ(database.NumCameras(), 1u);  // the first write was rolled back too
  DatabaseImage image;
  image.name = "a.png";
  image.camera_id = 1;
  database.WriteImage(image);
  database.WriteKeypoints(1, MakeKeypoints(3, false, 1));
  ExpectMentions(ErrorOf([&] { database.WriteKeypoints(1, MakeKeypoints(3, false, 1)); }),
                 {"keypoints of image 1"});
  // Foreign keys are on, as in colmap: no features for a missing image.
  ExpectMentions(ErrorOf([&] { database.WriteDescriptors(7, MakeDescriptors(2, 1)); }),
                 {"descriptors of image 7", "FOREIGN KEY"});
  Camera bad = MakeCamera(2);
  bad.params.pop_back();
  ExpectMentions(ErrorOf([&] { database.WriteCamera(bad); }), {"3 params", "needs 4"});
  database.WriteMatches(1, 2, MakeMatches(4));
  database.DeleteMatches(2, 1);
  EXPECT_FALSE(database.ExistsMatches(1, 2));
}

TEST(TwoViewGeometry, InvertTwiceIsIdentity) {
  const TwoViewGeometry geometry = MakeTwoViewGeometry();
  const TwoViewGeometry inverted = InvertTwoViewGeometry(geometry);
  EXPECT_EQ(*inverted.F, geometry.F->transpose());
  EXPECT_LT((*inverted.H * *geometry.H - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // cam1_from_cam2 composed with cam2_from_cam1 is the identity.
  const Eigen::Quaterniond q12((*geometry.qvec)(0), (*geometry.qvec)(1), (*geometry.qvec)(2),
                               (*geometry.qvec)(3));
  const Eigen::Quaterniond q21((*inverted.qvec)(0), (*inverted.qvec)(1), (*inverted.qvec)(2),
                               (*inverted.qvec)(3));
  EXPECT_LT((q21 * (q12 * Eigen::Vector3d(1, 2, 3) + *geometry.tvec) + *inverted.tvec -
             Eigen::Vector3d(1, 2, 3))
                .norm(),
            1e-12);
  const TwoViewGeometry twice = InvertTwoViewGeometry(inverted);
  EXPECT_EQ(twice.inlier_matches, geometry.inlier_matches);
  EXPECT_EQ(*twice.F, *geometry.F);
  EXPECT_LT((*twice.H - *geometry.H).norm(), 1e-9);
  EXPECT_LT((*twice.qvec - *geometry.qvec).norm(), 1e-15);
  EXPECT_LT((*twice.tvec - *geometry.tvec).norm(), 1e-14);
}

// Regression (found by test/fuzz/database_blobs_fuzzer.cc): COLMAP stores
// rows=0 and a NULL blob for pairs that failed verification; reading or
// writing such a pair against its stored orientation swapped the columns of
// an empty matrix, offsetting a null pointer. Under ANCHORLOC_SANITIZE (UBSan,
// no recovery) that aborted this test.
TEST(Database, EmptyMatchesInBothOrientations) {
  TempDir dir("db_empty_matches");
  Database database(dir / "database.db", Database::Mode::kReadWrite);
  const camera_t camera_id = database.WriteCamera(
      Camera::Create(kInvalidCameraId, CameraModelId::kSimpleRadial, 100.0, 64, 48));
  for (const char* name : {"a.png", "b.png"}) {
    DatabaseImage image;
    image.name = name;
    image.camera_id = camera_id;
    database.WriteImage(image);
  }
  TwoViewGeometry degenerate;
  degenerate.config = TwoViewGeometryConfig::kDegenerate;
  // Written as (2, 1): stored for (1, 2) after swapping / inverting.
  database.WriteMatches(2, 1, FeatureMatches());
  database.WriteTwoViewGeometry(2, 1, degenerate);
  EXPECT_EQ(database.ReadMatches(1, 2).rows(), 0);
  EXPECT_EQ(database.ReadMatches(2, 1).rows(), 0);
  for (const auto& [id1, id2] : {std::pair<image_t, image_t>{1, 2}, {2, 1}}) {
    const TwoViewGeometry read = database.ReadTwoViewGeometry(id1, id2);
    EXPECT_EQ(read.config, TwoViewGeometryConfig::kDegenerate);
    EXPECT_EQ(read.inlier_matches.rows(), 0);
    EXPECT_FALSE(read.F.has_value());
  }
  EXPECT_EQ(InvertTwoViewGeometry(degenerate).inlier_matches.rows(), 0);
}

}  // namespace
}  // namespace anchorloc
