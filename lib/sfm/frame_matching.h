// Matches computed for a frame where the database has none: guided 2D-3D
// matching of the 3D points a model image observes, projected with the
// frame's pose prior (spatial and temporal candidates), and brute force with
// Lowe's ratio test (retrieval candidates).
#pragma once

#include <vector>

#include "features/guided_matching.h"
#include "features/keypoint_grid.h"
#include "features/matching.h"
#include "features/types.h"
#include "geometry/rigid3.h"
#include "scene/camera.h"
#include "scene/reconstruction.h"

namespace anchorloc {

// The frame being registered: camera, keypoints (with a grid over them) and
// descriptors.
struct FrameFeatures {
  const Camera* camera = nullptr;
  const std::vector<Eigen::Vector2d>* keypoints = nullptr;
  const KeypointGrid* grid = nullptr;
  const FeatureDescriptors* descriptors = nullptr;
};

// Projects the 3D points `candidate_id` observes (those with ids up to
// max_point3D_id) with `cam_from_world` (the frame's prior) and matches each
// (with the candidate keypoint's descriptor) to the frame's keypoints within
// options.search_radius. Returns matches (frame keypoint, candidate
// keypoint), in increasing candidate keypoint.
std::vector<FeatureMatch> MatchObservedPointsGuided(const Reconstruction& reconstruction,
                                                    image_t candidate_id,
                                                    const FeatureDescriptors& candidate_descriptors,
                                                    const FrameFeatures& frame,
                                                    const Rigid3d& cam_from_world,
                                                    const GuidedMatchingOptions& options,
                                                    point3D_t max_point3D_id = kInvalidPoint3DId);

// Brute-force matches (frame keypoint, candidate keypoint) of all
// descriptors, COLMAP's CPU matcher semantics (features/matching.h).
std::vector<FeatureMatch> MatchBruteForce(const FeatureDescriptors& frame_descriptors,
                                          const FeatureDescriptors& candidate_descriptors,
                                          const FeatureMatchingOptions& options);

// The same matches with the two sides swapped.
std::vector<FeatureMatch> SwapMatches(const std::vector<FeatureMatch>& matches);

}  // namespace anchorloc
