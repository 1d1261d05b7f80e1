#include "synthetic/test_scene.h"

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "image/png_io.h"
#include "scene/reconstruction_io.h"
#include "support/test_support.h"
#include "synthetic/dark_centroid.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Ground-truth poses survive the text model's 17 significant digits to this (mm).
constexpr double kTextRoundTripTolerance = 1e-9;

TEST(TestScene, WritesImagesAndGroundTruth) {
  const test::TempDir dir("test_scene_files");
  TestSceneOptions options;
  options.num_frames = 4;
  const Reconstruction truth = RenderTestScene(options, dir.path());
  const TestScene scene = MakeTestScene(options);
  const Reconstruction read = ReadReconstructionText(dir / "ground_truth");
  ASSERT_EQ(read.NumImages(), 4u);
  ASSERT_EQ(read.NumCameras(), 1u);
  EXPECT_EQ(read.NumPoints3D(), 0u);
  EXPECT_EQ(read.GetCamera(1).model_id, CameraModelId::kSimpleRadial);
  EXPECT_EQ(read.GetCamera(1).params, scene.camera.params);
  for (image_t image_id = 1; image_id <= 4; ++image_id) {
    const Image& image = read.GetImage(image_id);
    const SyntheticFrame& frame = scene.frames[image_id - 1];
    EXPECT_EQ(image.name, frame.name);
    EXPECT_EQ(truth.GetImage(image_id).name, frame.name);
    EXPECT_NEAR((image.cam_from_world.translation - frame.cam_from_world.translation).norm(), 0.0,
                kTextRoundTripTolerance);
    EXPECT_NEAR(image.cam_from_world.rotation.angularDistance(frame.cam_from_world.rotation), 0.0,
                1e-12);
    const Bitmap bitmap = ReadPng(dir / "images" / frame.name);
    EXPECT_EQ(bitmap.width, 320);
    EXPECT_EQ(bitmap.height, 240);
    EXPECT_EQ(bitmap.channels, 1);
  }
  EXPECT_EQ(scene.frames[0].name, "frame_0000.png");
  EXPECT_THROW(MakeTestScene(TestSceneOptions{0, 320, 240, 1}), Error);
}

TEST(TestScene, SameSeedGivesByteIdenticalFiles) {
  const test::TempDir first("test_scene_a");
  const test::TempDir second("test_scene_b");
  const test::TempDir other_seed("test_scene_c");
  TestSceneOptions options;
  options.num_frames = 3;
  RenderTestScene(options, first.path());
  RenderTestScene(options, second.path());
  options.seed = 2;
  RenderTestScene(options, other_seed.path());
  for (const char* name : {"frame_0000.png", "frame_0001.png", "frame_0002.png"}) {
    EXPECT_TRUE(test::FilesIdentical(first / "images" / name, second / "images" / name)) << name;
    EXPECT_FALSE(test::FilesIdentical(first / "images" / name, other_seed / "images" / name));
  }
  for (const char* name : {"cameras.txt", "images.txt", "points3D.txt"}) {
    EXPECT_TRUE(
        test::FilesIdentical(first / "ground_truth" / name, second / "ground_truth" / name));
  }
}

// Every frame is well textured: the image spans most grey levels and has
// strong local contrast (what SIFT needs).
TEST(TestScene, FramesAreTextured) {
  TestSceneOptions options;
  options.num_frames = 5;
  const TestScene scene = MakeTestScene(options);
  const Renderer renderer(scene.scene, scene.camera, scene.render_options);
  for (size_t k = 0; k < scene.frames.size(); ++k) {
    const Bitmap bitmap = renderer.Render(scene.frames[k].cam_from_world, k);
    double gradient_sum = 0.0;
    int num_saturated = 0;
    for (int row = 0; row < bitmap.height; ++row) {
      for (int column = 0; column + 1 < bitmap.width; ++column) {
        gradient_sum += std::abs(bitmap.At(column + 1, row) - bitmap.At(column, row));
        if (bitmap.At(column, row) == 255) ++num_saturated;
      }
    }
    EXPECT_GT(gradient_sum / (bitmap.width * bitmap.height), 5.0) << k;  // grey levels per px
    EXPECT_LT(num_saturated, bitmap.width * bitmap.height / 20) << k;
  }
}

// The markers: where visible, the renderer's ray through the projected centre
// hits the centre exactly (1e-6 mm), and the dark disc is imaged there (0.5 px).
TEST(TestScene, MarkersAtTheirProjections) {
  constexpr double kExactHitTolerance = 1e-6;
  constexpr double kCentroidTolerancePx = 0.5;
  TestSceneOptions options;
  options.num_frames = 6;
  const TestScene scene = MakeTestScene(options);
  const Renderer renderer(scene.scene, scene.camera, scene.render_options);
  int num_checked = 0;
  for (size_t k = 0; k < scene.frames.size(); ++k) {
    const Rigid3d& cam_from_world = scene.frames[k].cam_from_world;
    const Bitmap bitmap = renderer.Render(cam_from_world, k);
    for (const SceneMarker& marker : scene.markers) {
      const Eigen::Vector3d center_in_cam = cam_from_world * marker.center;
      const Eigen::Vector2d pixel = scene.camera.ImgFromCam(center_in_cam);
      // Window: 1.5 dark radii, inside the bright ring (2 dark radii).
      const double window_px =
          1.5 * marker.radius_mm * scene.camera.MeanFocalLength() / center_in_cam.z();
      if (pixel.x() < window_px + 1 || pixel.y() < window_px + 1 ||
          pixel.x() > bitmap.width - window_px - 1 || pixel.y() > bitmap.height - window_px - 1) {
        continue;
      }
      const std::optional<SurfaceHit> hit =
          scene.scene.Intersect(renderer.PixelRay(cam_from_world, pixel));
      ASSERT_TRUE(hit.has_value());
      if (hit->surface_index != marker.surface_index) continue;  // behind the pillar or drum
      EXPECT_NEAR((hit->point - marker.center).norm(), 0.0, kExactHitTolerance);
      EXPECT_LT((test::DarkCentroid(bitmap, pixel, window_px) - pixel).norm(), kCentroidTolerancePx)
          << "frame " << k << " marker at " << marker.center.transpose();
      ++num_checked;
    }
  }
  EXPECT_GE(num_checked, 20);
}

// Rigid alignment errors of a reconstruction against the ground truth after
// the least-squares similarity of camera centres (Umeyama, PAMI 1991).
struct AlignmentErrors {
  int num_matched = 0;
  double rms_center_error_mm = 0.0;
  double max_rotation_error_deg = 0.0;
};

AlignmentErrors CompareToTruth(const Reconstruction& truth, const Reconstruction& estimate) {
  std::vector<const Image*> truth_images, estimate_images;
  for (const image_t image_id : estimate.ImageIds()) {
    const Image& image = estimate.GetImage(image_id);
    if (const Image* true_image = truth.FindImageWithName(image.name)) {
      truth_images.push_back(true_image);
      estimate_images.push_back(&image);
    }
  }
  AlignmentErrors errors;
  errors.num_matched = static_cast<int>(truth_images.size());
  if (errors.num_matched < 3) return errors;
  Eigen::Matrix3Xd from(3, errors.num_matched), to(3, errors.num_matched);
  for (int i = 0; i < errors.num_matched; ++i) {
    from.col(i) = ProjectionCenter(estimate_images[i]->cam_from_world);
    to.col(i) = ProjectionCenter(truth_images[i]->cam_from_world);
  }
  const Eigen::Matrix4d truth_from_estimate = Eigen::umeyama(from, to, true);
  const Eigen::Matrix3d scaled_rotation = truth_from_estimate.topLeftCorner<3, 3>();
  const Eigen::Matrix3d rotation = scaled_rotation / scaled_rotation.col(0).norm();
  double sum_squared = 0.0;
  for (int i = 0; i < errors.num_matched; ++i) {
    const Eigen::Vector3d aligned =
        scaled_rotation * from.col(i) + truth_from_estimate.topRightCorner<3, 1>();
    sum_squared += (aligned - to.col(i)).squaredNorm();
    const Eigen::Matrix3d estimate_cam_from_truth_world =
        estimate_images[i]->cam_from_world.rotation.toRotationMatrix() * rotation.transpose();
    const Eigen::AngleAxisd difference(
        estimate_cam_from_truth_world *
        truth_images[i]->cam_from_world.rotation.toRotationMatrix().transpose());
    errors.max_rotation_error_deg =
        std::max(errors.max_rotation_error_deg, difference.angle() * 180.0 / M_PI);
  }
  errors.rms_center_error_mm = std::sqrt(sum_squared / errors.num_matched);
  return errors;
}

// Real COLMAP (CPU SIFT, sequential matching, mapper) registers all 12
// frames of a shortened sweep in one model that matches the truth (seen:
// 0.12 mm RMS, 0.13 deg; 10 s of CPU).
TEST(TestScene, ColmapReconstructsEveryFrame) {
  const test::TempDir dir("test_scene_colmap");
  TestSceneOptions options;  // 320 x 240
  options.num_frames = 12;   // the same sweep in larger steps: a short test
  const Reconstruction truth = RenderTestScene(options, dir.path());
  const std::string database = test::ShellQuote((dir / "database.db").string());
  const std::string images = test::ShellQuote((dir / "images").string());
  const std::string sparse = test::ShellQuote((dir / "sparse").string());
  std::filesystem::create_directories(dir / "sparse");
  test::CommandResult result =
      test::RunColmap("feature_extractor --database_path " + database + " --image_path " + images +
                      " --ImageReader.single_camera 1 --ImageReader.camera_model SIMPLE_RADIAL"
                      " --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result = test::RunColmap("sequential_matcher --database_path " + database +
                           " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result = test::RunColmap("mapper --database_path " + database + " --image_path " + images +
                           " --output_path " + sparse + " --Mapper.num_threads 2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  ASSERT_TRUE(std::filesystem::is_directory(dir / "sparse" / "0")) << result.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "sparse" / "1"));  // one model, not several
  const Reconstruction estimate = ReadReconstructionBinary(dir / "sparse" / "0");
  EXPECT_EQ(estimate.NumImages(), static_cast<size_t>(options.num_frames));
  const AlignmentErrors errors = CompareToTruth(truth, estimate);
  EXPECT_EQ(errors.num_matched, options.num_frames);
  EXPECT_LT(errors.rms_center_error_mm, 1.0);
  EXPECT_LT(errors.max_rotation_error_deg, 0.5);
  RecordProperty("rms_center_error_mm", std::to_string(errors.rms_center_error_mm));
  RecordProperty("max_rotation_error_deg", std::to_string(errors.max_rotation_error_deg));
}

}  // namespace
}  // namespace anchorloc
