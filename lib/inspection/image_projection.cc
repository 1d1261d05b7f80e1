#include "inspection/image_projection.h"

namespace anchorloc {

bool InImage(const Camera& camera, const Eigen::Vector2d& pixel) {
  return pixel.x() >= 0.0 && pixel.y() >= 0.0 && pixel.x() <= camera.width &&
         pixel.y() <= camera.height;
}

std::optional<Eigen::Vector2d> ProjectIntoImage(const Camera& camera, const Rigid3d& cam_from_world,
                                                const Eigen::Vector3d& point) {
  const Eigen::Vector3d in_cam = cam_from_world * point;
  if (in_cam.z() <= 0.0) return std::nullopt;
  const Eigen::Vector2d pixel = camera.ImgFromCam(in_cam);
  if (!InImage(camera, pixel)) return std::nullopt;
  return pixel;
}

}  // namespace anchorloc
