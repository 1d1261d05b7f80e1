// The feature data of COLMAP's database (colmap/feature/types.h): keypoints,
// descriptors and matches of images. Here in the scene layer, beside the
// database that stores them; the features layer above computes them.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

namespace anchorloc {

// Keypoints of one image. Row i of `xy` is keypoint i in pixels (COLMAP's
// convention: the top-left corner of the image is (0, 0)).
struct FeatureKeypoints {
  Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor> xy;
  // Affine shape (a11, a12, a21, a22) per keypoint; zero rows if the blob had
  // only x and y. A 4-column blob (x, y, scale, orientation) is converted.
  Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor> affine;

  size_t size() const { return static_cast<size_t>(xy.rows()); }
  bool HasAffineShape() const { return affine.rows() > 0; }
};

// Descriptors of one image, one row per keypoint (128 columns for SIFT).
using FeatureDescriptors = Eigen::Matrix<uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Matches between two images: row = (point2D_idx in image 1, in image 2).
using FeatureMatches = Eigen::Matrix<uint32_t, Eigen::Dynamic, 2, Eigen::RowMajor>;

}  // namespace anchorloc
