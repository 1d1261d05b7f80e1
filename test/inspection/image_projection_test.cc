#include "inspection/image_projection.h"

#include <gtest/gtest.h>

namespace anchorloc {
namespace {

// SIMPLE_RADIAL f = 100 px, 200 x 200, k = -0.05: the distortion
// r (1 + k r^2) peaks at r = 2.58 and comes back to 0 at r = 4.47, so a point
// at 4.5 units off the axis (77 degrees) projects next to the principal point.
Camera FoldingCamera() {
  Camera camera = Camera::Create(1, CameraModelId::kSimpleRadial, 100, 200, 200);
  camera.params = {100.0, 100.0, 100.0, -0.05};
  return camera;
}

TEST(ProjectIntoImage, SeesAPointInTheFieldOfView) {
  const Camera camera = FoldingCamera();
  const Eigen::Vector3d point(0.3, -0.2, 1.0);
  const std::optional<Eigen::Vector2d> pixel = ProjectIntoImage(camera, Rigid3d(), point);
  ASSERT_TRUE(pixel.has_value());
  EXPECT_LT((*pixel - camera.ImgFromCam(point)).norm(), 1e-12);
  EXPECT_FALSE(ProjectIntoImage(camera, Rigid3d(), -point).has_value());  // behind
}

TEST(ProjectIntoImage, DoesNotSeeAPointTheDistortionFoldsIntoTheImage) {
  const Camera camera = FoldingCamera();
  const Eigen::Vector3d point(4.5, 0.0, 1.0);
  ASSERT_TRUE(InImage(camera, camera.ImgFromCam(point)));  // the fold lands inside
  EXPECT_FALSE(ProjectIntoImage(camera, Rigid3d(), point).has_value());
}

TEST(InImage, KeepsTheBorderFractionInside) {
  const Camera camera = FoldingCamera();
  EXPECT_TRUE(InImage(camera, Eigen::Vector2d(0.0, 200.0)));
  EXPECT_FALSE(InImage(camera, Eigen::Vector2d(5.0, 100.0), 0.05));  // 10 px margin
  EXPECT_TRUE(InImage(camera, Eigen::Vector2d(10.0, 190.0), 0.05));
}

}  // namespace
}  // namespace anchorloc
