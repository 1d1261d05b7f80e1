// Where a camera sees a 3D point: the pixel tests the inspection tools share.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "scene/camera.h"

namespace anchorloc {

// True if `pixel` lies in the camera's image (its edges included), at least
// `border_fraction` of its width and height inside the border.
bool InImage(const Camera& camera, const Eigen::Vector2d& pixel, double border_fraction = 0.0);

// The pixel where the camera sees `point`, if it is in front and in the image
// and the pixel's ray passes through it (half a pixel): a point the lens
// distortion folds into the image from outside the field of view is not seen.
std::optional<Eigen::Vector2d> ProjectIntoImage(const Camera& camera, const Rigid3d& cam_from_world,
                                                const Eigen::Vector3d& point);

}  // namespace anchorloc
