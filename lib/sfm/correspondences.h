// 2D-3D correspondences of a frame collected through its 2D-2D matches with
// images of the model: keypoint i of the frame matched to keypoint j of a
// model image that observes 3D point p gives (i, p). Several candidates vote;
// each keypoint keeps its few most voted 3D points, so that RANSAC can still
// pick the true one where a repeated part outvoted it.
#pragma once

#include <unordered_map>
#include <vector>

#include "features/types.h"
#include "scene/reconstruction.h"
#include "util/types.h"

namespace anchorloc {

// One correspondence of a frame's keypoint with a 3D point of the model.
struct Correspondence2D3D {
  point2D_t point2D_idx = kInvalidPoint2DIdx;
  point3D_t point3D_id = kInvalidPoint3DId;
  size_t num_votes = 0;  // matches that proposed it
  // A match with an image that observes the point proposed it (not only a
  // match with a frame whose keypoint was linked to the point).
  bool from_reference_image = false;
};

// Number of distinct keypoints among correspondences sorted by keypoint
// index (as CorrespondenceCollector::Resolve returns them).
size_t CountKeypoints(const std::vector<Correspondence2D3D>& correspondences);

// The pixel (of `keypoints`, the frame's) and the 3D point (of `model`) of
// each correspondence, in order: the input of EstimateFramePose.
void CorrespondencePoints(const Reconstruction& model,
                          const std::vector<Eigen::Vector2d>& keypoints,
                          const std::vector<Correspondence2D3D>& correspondences,
                          std::vector<Eigen::Vector2d>* points2D,
                          std::vector<Eigen::Vector3d>* points3D);

// Accumulates votes (keypoint, 3D point) and resolves them per keypoint.
class CorrespondenceCollector {
 public:
  // One vote for keypoint point2D_idx of the frame seeing point3D_id, cast
  // by a match with a reference image or not.
  void Add(point2D_t point2D_idx, point3D_t point3D_id, bool from_reference_image = true);

  // Adds a vote for every match (frame keypoint, candidate keypoint) whose
  // candidate keypoint has a 3D point in `reconstruction` with an id of at
  // most max_point3D_id; returns how many. Throws anchorloc::Error if a
  // candidate keypoint index is out of range.
  size_t AddMatches(const Reconstruction& reconstruction, image_t candidate_image_id,
                    const std::vector<FeatureMatch>& frame_to_candidate,
                    bool from_reference_image = true, point3D_t max_point3D_id = kInvalidPoint3DId);

  // Votes received so far (before resolving).
  size_t NumVotes() const { return num_votes_; }

  // Up to max_per_keypoint correspondences per keypoint: its 3D points by
  // decreasing votes (ties: the one voted for first); sorted by keypoint
  // index, then votes.
  std::vector<Correspondence2D3D> Resolve(size_t max_per_keypoint = 1) const;

 private:
  struct Candidate {
    point3D_t point3D_id;
    size_t num_votes;
    bool from_reference_image;
  };
  std::unordered_map<point2D_t, std::vector<Candidate>> votes_;
  size_t num_votes_ = 0;
};

}  // namespace anchorloc
