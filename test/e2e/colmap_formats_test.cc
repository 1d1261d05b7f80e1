// The format layer against the real colmap 3.8 binary: a rendered scene is
// extracted, matched and reconstructed by colmap; our readers and writers
// must reproduce its files byte for byte, and colmap must accept ours.
#include <filesystem>
#include <map>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "support/test_support.h"
#include "synthetic/test_scene.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::RunColmap;
using test::ShellQuote;

constexpr const char* kModelFiles[] = {"cameras", "images", "points3D"};

// Renders the test scene once and runs colmap's chain on it; shared by all tests.
class ColmapFormatsTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir("colmap_formats");
    TestSceneOptions options;
    options.num_frames = 20;
    RenderTestScene(options, dir_->path());
    const std::string database = ShellQuote((dir_->path() / "database.db").string());
    const std::string images = ShellQuote((dir_->path() / "images").string());
    const fs::path sparse = dir_->path() / "sparse";
    fs::create_directories(sparse);
    colmap_log_ = new std::string;
    for (const std::string& arguments :
         {"feature_extractor --database_path " + database + " --image_path " + images +
              " --ImageReader.single_camera 1 --ImageReader.camera_model SIMPLE_RADIAL"
              " --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2",
          "sequential_matcher --database_path " + database +
              " --SiftMatching.use_gpu 0 --SequentialMatching.overlap 5",
          "mapper --database_path " + database + " --image_path " + images + " --output_path " +
              ShellQuote(sparse.string()) + " --Mapper.num_threads 2"}) {
      const test::CommandResult result = RunColmap(arguments);
      *colmap_log_ += result.output;
      if (result.exit_code != 0) return;
    }
    model_ = sparse / "0";
    fs::create_directories(dir_->path() / "colmap_txt");
    RunColmap("model_converter --input_path " + ShellQuote(model_.string()) + " --output_path " +
              ShellQuote((dir_->path() / "colmap_txt").string()) + " --output_type TXT");
  }

  static void TearDownTestSuite() {
    delete dir_;
    delete colmap_log_;
  }

  void SetUp() override {
    ASSERT_TRUE(fs::exists(model_ / "images.bin")) << "colmap chain failed:\n" << *colmap_log_;
  }

  // Counts that `colmap model_analyzer` prints for a model folder.
  static std::map<std::string, long> AnalyzeModel(const fs::path& folder) {
    const test::CommandResult result =
        RunColmap("model_analyzer --path " + ShellQuote(folder.string()));
    EXPECT_EQ(result.exit_code, 0) << result.output;
    std::map<std::string, long> counts;
    const std::regex line(R"((Cameras|Images|Registered images|Points|Observations): (\d+))");
    for (std::sregex_iterator it(result.output.begin(), result.output.end(), line), end; it != end;
         ++it) {
      counts[(*it)[1]] = std::stol((*it)[2]);
    }
    return counts;
  }

  // Output of the sqlite3 command-line tool for one query, trimmed.
  static std::string Sqlite(const std::string& query) {
    const test::CommandResult result = test::RunCommand(
        "sqlite3 " + ShellQuote((dir_->path() / "database.db").string()) + " " + ShellQuote(query));
    EXPECT_EQ(result.exit_code, 0) << result.output;
    return StringTrim(result.output);
  }

  static test::TempDir* dir_;
  static std::string* colmap_log_;
  static fs::path model_;
};

test::TempDir* ColmapFormatsTest::dir_ = nullptr;
std::string* ColmapFormatsTest::colmap_log_ = nullptr;
fs::path ColmapFormatsTest::model_;

TEST_F(ColmapFormatsTest, BinaryModelRewrittenByteIdentical) {
  const Reconstruction reconstruction = ReadReconstructionBinary(model_);
  EXPECT_EQ(reconstruction.NumImages(), 20u) << "colmap should register every frame";
  const fs::path ours = dir_->path() / "ours_bin";
  fs::create_directories(ours);
  WriteReconstructionBinary(reconstruction, ours);
  for (const char* name : kModelFiles) {
    const std::string file = std::string(name) + ".bin";
    EXPECT_TRUE(test::FilesIdentical(model_ / file, ours / file)) << file;
  }
}

TEST_F(ColmapFormatsTest, TextModelRewrittenByteIdentical) {
  const fs::path colmap_txt = dir_->path() / "colmap_txt";
  ASSERT_TRUE(fs::exists(colmap_txt / "images.txt"));
  const Reconstruction reconstruction = ReadReconstructionText(colmap_txt);
  const fs::path ours = dir_->path() / "ours_txt";
  fs::create_directories(ours);
  WriteReconstructionText(reconstruction, ours);
  for (const char* name : kModelFiles) {
    const std::string file = std::string(name) + ".txt";
    EXPECT_TRUE(test::FilesIdentical(colmap_txt / file, ours / file)) << file;
  }
}

TEST_F(ColmapFormatsTest, ColmapAcceptsOurModelAndCountsAgree) {
  const Reconstruction reconstruction = ReadReconstruction(model_);
  const fs::path ours = dir_->path() / "ours_for_colmap";
  fs::create_directories(ours);
  WriteReconstructionBinary(reconstruction, ours);

  const std::map<std::string, long> counts = AnalyzeModel(ours);
  ASSERT_EQ(counts.size(), 5u) << "model_analyzer output not understood";
  EXPECT_EQ(counts.at("Cameras"), static_cast<long>(reconstruction.NumCameras()));
  EXPECT_EQ(counts.at("Images"), static_cast<long>(reconstruction.NumImages()));
  EXPECT_EQ(counts.at("Registered images"), static_cast<long>(reconstruction.NumImages()));
  EXPECT_EQ(counts.at("Points"), static_cast<long>(reconstruction.NumPoints3D()));
  EXPECT_EQ(counts.at("Observations"), static_cast<long>(reconstruction.NumObservations()));

  // colmap converts our binary model to text, and that text reads back equal.
  const fs::path converted = dir_->path() / "ours_converted";
  fs::create_directories(converted);
  const test::CommandResult result =
      RunColmap("model_converter --input_path " + ShellQuote(ours.string()) + " --output_path " +
                ShellQuote(converted.string()) + " --output_type TXT");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const Reconstruction reread = ReadReconstructionText(converted);
  EXPECT_EQ(reread.NumPoints3D(), reconstruction.NumPoints3D());
  EXPECT_EQ(reread.NumObservations(), reconstruction.NumObservations());
  for (const image_t image_id : reconstruction.ImageIds()) {
    const Image& a = reconstruction.GetImage(image_id);
    const Image& b = reread.GetImage(image_id);
    EXPECT_EQ(a.name, b.name);
    // Text keeps 17 significant digits: doubles survive exactly.
    EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
    EXPECT_EQ(a.points2D.size(), b.points2D.size());
  }
}

TEST_F(ColmapFormatsTest, DatabaseCountsEqualSqlite) {
  const Database database(dir_->path() / "database.db");
  EXPECT_EQ(std::to_string(database.NumImages()), Sqlite("SELECT COUNT(*) FROM images;"));
  EXPECT_EQ(std::to_string(database.NumCameras()), Sqlite("SELECT COUNT(*) FROM cameras;"));
  size_t total_keypoints = 0;
  size_t total_descriptors = 0;
  for (const image_t image_id : database.ReadAllImageIds()) {
    const FeatureKeypoints keypoints = database.ReadKeypoints(image_id);
    const FeatureDescriptors descriptors = database.ReadDescriptors(image_id);
    EXPECT_EQ(keypoints.size(), database.NumKeypoints(image_id));
    EXPECT_EQ(static_cast<size_t>(descriptors.rows()), keypoints.size());
    EXPECT_EQ(descriptors.cols(), 128);
    total_keypoints += keypoints.size();
    total_descriptors += static_cast<size_t>(descriptors.rows());
  }
  EXPECT_GT(total_keypoints, 20u * 100u) << "the scene should give >100 features a frame";
  EXPECT_EQ(std::to_string(total_keypoints), Sqlite("SELECT SUM(rows) FROM keypoints;"));
  EXPECT_EQ(std::to_string(total_descriptors), Sqlite("SELECT SUM(rows) FROM descriptors;"));

  size_t total_matches = 0;
  for (const ImagePairCount& pair : database.ReadMatchedImagePairs()) {
    total_matches += database.ReadMatches(pair.image_id1, pair.image_id2).rows();
  }
  EXPECT_EQ(std::to_string(total_matches), Sqlite("SELECT SUM(rows) FROM matches;"));
  size_t total_inliers = 0;
  for (const ImagePairCount& pair : database.ReadVerifiedImagePairs()) {
    const TwoViewGeometry geometry = database.ReadTwoViewGeometry(pair.image_id1, pair.image_id2);
    EXPECT_EQ(static_cast<size_t>(geometry.inlier_matches.rows()), pair.count);
    total_inliers += geometry.inlier_matches.rows();
  }
  EXPECT_EQ(std::to_string(total_inliers), Sqlite("SELECT SUM(rows) FROM two_view_geometries;"));
}

}  // namespace
}  // namespace anchorloc
