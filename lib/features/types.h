// Feature matches as the matchers return them, and their conversion to the
// database's match matrix. FeatureDescriptors and FeatureKeypoints are the
// database's types (scene/database.h).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "scene/database.h"
#include "util/types.h"

namespace anchorloc {

// Length of a SIFT descriptor; FeatureDescriptors given to the matchers must
// have this many columns. Values are COLMAP's uint8 encoding: a unit vector
// (after its default L1-root normalization) times 512, rounded and clamped to
// [0, 255] (colmap feature/utils.cc).
constexpr int kSiftDescriptorDim = 128;

// A correspondence between keypoint point2D_idx1 of the first image and
// keypoint point2D_idx2 of the second.
struct FeatureMatch {
  point2D_t point2D_idx1 = kInvalidPoint2DIdx;
  point2D_t point2D_idx2 = kInvalidPoint2DIdx;
  bool operator==(const FeatureMatch& other) const {
    return point2D_idx1 == other.point2D_idx1 && point2D_idx2 == other.point2D_idx2;
  }
  bool operator!=(const FeatureMatch& other) const { return !(*this == other); }
};

// The database's N x 2 match matrix of a list of matches, and back.
FeatureMatches ToMatchMatrix(const std::vector<FeatureMatch>& matches);
std::vector<FeatureMatch> FromMatchMatrix(const FeatureMatches& matches);

// Keypoint positions (pixels) as double vectors, the form the guided matchers
// take.
std::vector<Eigen::Vector2d> KeypointPositions(const FeatureKeypoints& keypoints);

}  // namespace anchorloc
