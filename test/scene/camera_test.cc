#include "scene/camera.h"

#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "scene/camera_models_impl.h"
#include "util/error.h"

namespace anchorloc {
namespace {

constexpr double kPixelTolerance = 1e-9;
constexpr double kNormalizedTolerance = 1e-12;

Camera OpenCVCamera() {
  Camera camera;
  camera.camera_id = 3;
  camera.model_id = CameraModelId::kOpenCV;
  camera.width = 1920;
  camera.height = 1080;
  camera.params = {1210, 1190, 955, 545, -0.12, 0.03, 0.001, -0.0005};
  return camera;
}

TEST(Camera, CreateUsesColmapDefaults) {
  const Camera camera = Camera::Create(7, CameraModelId::kSimpleRadial, 1500, 1280, 720);
  EXPECT_EQ(camera.camera_id, 7u);
  EXPECT_EQ(camera.model_id, CameraModelId::kSimpleRadial);
  EXPECT_EQ(camera.width, 1280u);
  EXPECT_EQ(camera.height, 720u);
  EXPECT_EQ(camera.params, (std::vector<double>{1500, 640, 360, 0}));
  EXPECT_TRUE(camera.HasValidParams());
  EXPECT_THROW(Camera::Create(1, CameraModelId::kFOV, 1000, 640, 480), Error);
}

TEST(Camera, AccessorsFollowParameterLayout) {
  const Camera camera = OpenCVCamera();
  EXPECT_EQ(camera.FocalLengthX(), 1210);
  EXPECT_EQ(camera.FocalLengthY(), 1190);
  EXPECT_EQ(camera.PrincipalPointX(), 955);
  EXPECT_EQ(camera.PrincipalPointY(), 545);
  EXPECT_EQ(camera.MeanFocalLength(), 1200);
  EXPECT_EQ(camera.ExtraParamsIdxs(), (std::vector<size_t>{4, 5, 6, 7}));

  const Camera simple = Camera::Create(1, CameraModelId::kSimplePinhole, 800, 640, 480);
  EXPECT_EQ(simple.FocalLengthX(), 800);
  EXPECT_EQ(simple.FocalLengthY(), 800);
  EXPECT_EQ(simple.MeanFocalLength(), 800);
  EXPECT_EQ(simple.PrincipalPointIdxs(), (std::vector<size_t>{1, 2}));
}

TEST(Camera, ThresholdIsPixelsOverMeanFocalLength) {
  const Camera camera = OpenCVCamera();
  EXPECT_DOUBLE_EQ(camera.CamFromImgThreshold(12.0), 12.0 / 1200.0);
  EXPECT_DOUBLE_EQ(camera.CamFromImgThreshold(0.0), 0.0);
}

TEST(Camera, ProjectionAgreesWithTemplatedModelAndRoundTrips) {
  const Camera camera = OpenCVCamera();
  const Eigen::Vector3d point_in_cam(-0.7, 0.35, 2.0);
  const Eigen::Vector2d pixel = camera.ImgFromCam(point_in_cam);
  double x = 0, y = 0;
  OpenCVCameraModel::ImgFromCam(camera.params.data(), point_in_cam.x(), point_in_cam.y(),
                                point_in_cam.z(), &x, &y);
  EXPECT_EQ(pixel.x(), x);
  EXPECT_EQ(pixel.y(), y);

  const Eigen::Vector2d normalized = camera.CamFromImg(pixel);
  EXPECT_NEAR(normalized.x(), -0.35, kNormalizedTolerance);
  EXPECT_NEAR(normalized.y(), 0.175, kNormalizedTolerance);

  const Eigen::Vector3d ray = camera.CamRayFromImg(pixel);
  EXPECT_NEAR(ray.norm(), 1.0, kNormalizedTolerance);
  EXPECT_NEAR((ray - point_in_cam.normalized()).norm(), 0.0, kNormalizedTolerance);

  const Eigen::Vector2d corner(0.0, 0.0);
  const Eigen::Vector2d back = camera.ImgFromCam(camera.CamFromImg(corner).homogeneous());
  EXPECT_NEAR((back - corner).norm(), 0.0, kPixelTolerance);
}

TEST(Camera, HasValidParamsChecksModelAndCount) {
  Camera camera = OpenCVCamera();
  EXPECT_TRUE(camera.HasValidParams());
  camera.params.pop_back();
  EXPECT_FALSE(camera.HasValidParams());
  camera.model_id = CameraModelId::kFOV;
  camera.params = {1000, 1000, 320, 240, 0.01};
  EXPECT_FALSE(camera.HasValidParams());
}

TEST(Camera, ProjectionThrowsOnBadParamsOrModel) {
  Camera camera = OpenCVCamera();
  camera.params.resize(4);
  try {
    camera.ImgFromCam(Eigen::Vector3d(0, 0, 1));
    ADD_FAILURE() << "expected anchorloc::Error";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("Camera 3"), std::string::npos) << message;
    EXPECT_NE(message.find("4 parameters, expected 8"), std::string::npos) << message;
  }
  camera.model_id = CameraModelId::kThinPrismFisheye;
  camera.params.assign(12, 0.0);
  try {
    camera.CamFromImg(Eigen::Vector2d(1, 1));
    ADD_FAILURE() << "expected anchorloc::Error";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("10 (THIN_PRISM_FISHEYE) is not supported"), std::string::npos)
        << message;
  }
}

TEST(Camera, HasBogusParamsAsColmap) {
  // COLMAP 3.8's mapper defaults: focal ratio in [0.1, 10], |extra| <= 1.
  constexpr double kMinRatio = 0.1, kMaxRatio = 10, kMaxExtra = 1;
  Camera camera = OpenCVCamera();
  EXPECT_FALSE(camera.HasBogusParams(kMinRatio, kMaxRatio, kMaxExtra));
  camera.params[2] = -1;  // cx outside the image
  EXPECT_TRUE(camera.HasBogusParams(kMinRatio, kMaxRatio, kMaxExtra));
  camera = OpenCVCamera();
  camera.params[1] = 150;  // fy / 1920 < 0.1
  EXPECT_TRUE(camera.HasBogusParams(kMinRatio, kMaxRatio, kMaxExtra));
  camera = OpenCVCamera();
  camera.params[5] = -1.5;  // |k2| > 1
  EXPECT_TRUE(camera.HasBogusParams(kMinRatio, kMaxRatio, kMaxExtra));
}

}  // namespace
}  // namespace anchorloc
