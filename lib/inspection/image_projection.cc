#include "inspection/image_projection.h"

namespace anchorloc {

bool InImage(const Camera& camera, const Eigen::Vector2d& pixel, double border_fraction) {
  const double margin_x = border_fraction * camera.width;
  const double margin_y = border_fraction * camera.height;
  return pixel.x() >= margin_x && pixel.y() >= margin_y && pixel.x() <= camera.width - margin_x &&
         pixel.y() <= camera.height - margin_y;
}

std::optional<Eigen::Vector2d> ProjectIntoImage(const Camera& camera, const Rigid3d& cam_from_world,
                                                const Eigen::Vector3d& point) {
  const Eigen::Vector3d in_cam = cam_from_world * point;
  if (in_cam.z() <= 0.0) return std::nullopt;
  const Eigen::Vector2d pixel = camera.ImgFromCam(in_cam);
  if (!InImage(camera, pixel)) return std::nullopt;
  // A point far outside the field of view can fold into the image where the
  // distortion stops growing with the radius; the pixel's ray then misses it.
  constexpr double kMaxRoundTripErrorPx = 0.5;
  if (!((camera.CamFromImg(pixel) - in_cam.hnormalized()).norm() * camera.MeanFocalLength() <=
        kMaxRoundTripErrorPx)) {
    return std::nullopt;
  }
  return pixel;
}

}  // namespace anchorloc
