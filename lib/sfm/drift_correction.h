// Spreading a re-acquired frame's correction back over the frames tracked to
// it, as a loop closure spreads its correction over the loop (Strasdat et al.,
// "Scale Drift-Aware Large Scale Monocular SLAM", RSS 2010; here rigid, and
// linear in the path travelled).
#pragma once

#include <vector>

#include "geometry/rigid3.h"
#include "scene/reconstruction.h"

namespace anchorloc {

// What SpreadDriftCorrection moved.
struct DriftCorrection {
  size_t num_images = 0;
  size_t num_points = 0;
  // The correction at the re-acquired frame: how far its tracked centre moved
  // (model units) and how much it turned (degrees).
  double shift = 0.0;
  double rotation_deg = 0.0;
};

// The world motion that takes the re-acquired frame's tracked pose to its
// re-acquired pose (corrected_from_world = reacquired^-1 * tracked), applied
// in part to `segment`:
// the registered images tracked from `start` (which stays) up to the frame,
// in tracking order. An image's share is the path from `start`'s centre
// through the segment's centres to its own, over the path on to the tracked
// centre; the motion turns about that centre. Each point with an id above
// `max_frozen_point3D_id` that a segment image observes moves by the mean
// share of its observers (0 for those outside the segment). Throws if an
// image is not in `model`.
DriftCorrection SpreadDriftCorrection(image_t start, const std::vector<image_t>& segment,
                                      const Rigid3d& tracked_cam_from_world,
                                      const Rigid3d& reacquired_cam_from_world,
                                      point3D_t max_frozen_point3D_id, Reconstruction* model);

// The share `fraction` (0: identity, 1: all) of the world motion
// `corrected_from_world`, turning about `pivot`: x -> R^f (x - p) + p + f d,
// with d what the whole motion does to p.
Rigid3d PartialCorrection(const Rigid3d& corrected_from_world, const Eigen::Vector3d& pivot,
                          double fraction);

}  // namespace anchorloc
