#include "features/types.h"

namespace anchorloc {

FeatureMatches ToMatchMatrix(const std::vector<FeatureMatch>& matches) {
  FeatureMatches matrix(matches.size(), 2);
  for (size_t i = 0; i < matches.size(); ++i) {
    matrix(i, 0) = matches[i].point2D_idx1;
    matrix(i, 1) = matches[i].point2D_idx2;
  }
  return matrix;
}

std::vector<FeatureMatch> FromMatchMatrix(const FeatureMatches& matrix) {
  std::vector<FeatureMatch> matches(matrix.rows());
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
    matches[i] = FeatureMatch{matrix(i, 0), matrix(i, 1)};
  }
  return matches;
}

std::vector<Eigen::Vector2d> KeypointPositions(const FeatureKeypoints& keypoints) {
  std::vector<Eigen::Vector2d> positions(keypoints.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    positions[i] = keypoints.xy.row(i).transpose().cast<double>();
  }
  return positions;
}

}  // namespace anchorloc
