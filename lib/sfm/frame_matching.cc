#include "sfm/frame_matching.h"

#include <glog/logging.h>

#include "util/error.h"

namespace anchorloc {

std::vector<FeatureMatch> MatchObservedPointsGuided(
    const Reconstruction& reconstruction, image_t candidate_id,
    const FeatureDescriptors& candidate_descriptors, const FrameFeatures& frame,
    const Rigid3d& cam_from_world, const GuidedMatchingOptions& options, point3D_t max_point3D_id) {
  CHECK(frame.camera && frame.keypoints && frame.grid && frame.descriptors);
  const Image& candidate = reconstruction.GetImage(candidate_id);
  if (static_cast<size_t>(candidate_descriptors.rows()) != candidate.points2D.size()) {
    ThrowError("image ", candidate_id, " (", candidate.name, "): ", candidate_descriptors.rows(),
               " descriptors in the database but ", candidate.points2D.size(),
               " points2D in the model");
  }
  std::vector<point2D_t> observing;
  std::vector<Eigen::Vector3d> points3D;
  for (point2D_t idx = 0; idx < candidate.points2D.size(); ++idx) {
    const Point2D& point2D = candidate.points2D[idx];
    if (!point2D.HasPoint3D() || point2D.point3D_id > max_point3D_id) continue;
    observing.push_back(idx);
    points3D.push_back(reconstruction.GetPoint3D(point2D.point3D_id).xyz);
  }
  std::vector<FeatureMatch> matches;
  if (observing.empty()) return matches;
  FeatureDescriptors point_descriptors(static_cast<Eigen::Index>(observing.size()),
                                       candidate_descriptors.cols());
  for (size_t i = 0; i < observing.size(); ++i) {
    point_descriptors.row(static_cast<Eigen::Index>(i)) = candidate_descriptors.row(observing[i]);
  }
  const std::vector<Point3DMatch> point_matches =
      MatchProjectedPoints(*frame.camera, cam_from_world, points3D, point_descriptors, *frame.grid,
                           *frame.descriptors, options);
  matches.reserve(point_matches.size());
  for (const Point3DMatch& match : point_matches) {
    matches.push_back({match.point2D_idx, observing[match.point_idx]});
  }
  return matches;
}

std::vector<FeatureMatch> MatchBruteForce(const FeatureDescriptors& frame_descriptors,
                                          const FeatureDescriptors& candidate_descriptors,
                                          const FeatureMatchingOptions& options) {
  return MatchDescriptors(frame_descriptors, candidate_descriptors, options);
}

std::vector<FeatureMatch> SwapMatches(const std::vector<FeatureMatch>& matches) {
  std::vector<FeatureMatch> swapped;
  swapped.reserve(matches.size());
  for (const FeatureMatch& match : matches) {
    swapped.push_back({match.point2D_idx2, match.point2D_idx1});
  }
  return swapped;
}

}  // namespace anchorloc
