#include "features/sift_extraction.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

// A dark Gaussian blob: centre (COLMAP convention) and standard deviation
// (px).
struct Blob {
  Eigen::Vector2d centre;
  double sigma;
};

// A bright 320 x 240 image with dark blobs.
Bitmap Blobs(const std::vector<Blob>& blobs) {
  Bitmap bitmap(320, 240, 1);
  for (int r = 0; r < bitmap.height; ++r) {
    for (int c = 0; c < bitmap.width; ++c) {
      double value = 220.0;
      for (const Blob& blob : blobs) {
        const double d2 = (Eigen::Vector2d(c + 0.5, r + 0.5) - blob.centre).squaredNorm();
        value -= 180.0 * std::exp(-d2 / (2.0 * blob.sigma * blob.sigma));
      }
      bitmap.At(c, r) = static_cast<uint8_t>(std::lround(std::clamp(value, 0.0, 255.0)));
    }
  }
  return bitmap;
}

double Scale(const FeatureKeypoints& keypoints, Eigen::Index i) {
  return keypoints.affine.row(i).head<2>().norm();
}

// A blob of sigma 4 px is a keypoint at its centre (within 0.3 px) whose
// scale is the blob's (within 25%: the scale-normalised Laplacian of a
// Gaussian blob peaks at its sigma).
TEST(ExtractSift, FindsABlobAtItsCentreAndScale) {
  const Eigen::Vector2d centre(100.3, 80.7);
  const SiftFeatures features = ExtractSift(Blobs({{centre, 4.0}}), {});
  ASSERT_EQ(features.descriptors.rows(), static_cast<Eigen::Index>(features.keypoints.size()));
  ASSERT_EQ(features.descriptors.cols(), 128);
  bool found = false;
  for (Eigen::Index i = 0; i < features.keypoints.xy.rows(); ++i) {
    const Eigen::Vector2d xy = features.keypoints.xy.row(i).cast<double>();
    if ((xy - centre).norm() < 0.3 && std::abs(Scale(features.keypoints, i) / 4.0 - 1.0) < 0.25) {
      found = true;
    }
  }
  EXPECT_TRUE(found) << features.keypoints.size() << " keypoints";
}

// Descriptors are unit vectors times 512 in bytes: L2 norms within 20% of
// 512 (entries over 255 are clamped, so slightly under).
TEST(ExtractSift, EncodesDescriptorsAsColmapDoes) {
  const SiftFeatures features = ExtractSift(
      Blobs({{{60, 60}, 3.0}, {{200, 90}, 3.0}, {{150, 180}, 4.0}, {{260, 200}, 5.0}}), {});
  ASSERT_GT(features.keypoints.size(), 0u);
  for (Eigen::Index i = 0; i < features.descriptors.rows(); ++i) {
    const double norm = features.descriptors.row(i).cast<double>().norm();
    EXPECT_GT(norm, 0.8 * 512.0);
    EXPECT_LE(norm, 512.0 + 128 * 0.5);  // rounding
  }
}

// A budget keeps whole levels, the coarsest first: the full extraction's
// last rows, more than the budget (the level that passes it is kept), every
// dropped keypoint finer than every kept one (within the spread of scales in
// a level, 2^(1/3)).
TEST(ExtractSift, ABudgetKeepsTheCoarsestLevels) {
  // 40 blobs of 3, 4 and 5.5 px on a grid 37 x 45 px apart.
  std::vector<Blob> blobs;
  for (int k = 0; k < 40; ++k) {
    blobs.push_back({{20.0 + 37.0 * (k % 8), 20.0 + 45.0 * (k / 8)},
                     (k % 3 == 0   ? 3.0
                      : k % 3 == 1 ? 4.0
                                   : 5.5)});
  }
  const Bitmap bitmap = Blobs(blobs);
  const SiftFeatures all = ExtractSift(bitmap, {});
  SiftExtractionOptions options;
  options.max_num_features = static_cast<int>(all.keypoints.size() / 3);
  const SiftFeatures kept = ExtractSift(bitmap, options);
  ASSERT_LT(kept.keypoints.size(), all.keypoints.size());
  EXPECT_GT(kept.keypoints.size(), static_cast<size_t>(options.max_num_features));
  // Kept keypoints are the full extraction's last rows (coarsest levels last).
  const Eigen::Index offset = all.keypoints.xy.rows() - kept.keypoints.xy.rows();
  EXPECT_EQ(kept.keypoints.xy, all.keypoints.xy.bottomRows(kept.keypoints.xy.rows()));
  EXPECT_EQ(kept.descriptors, all.descriptors.bottomRows(kept.descriptors.rows()));
  double min_kept = 1e9, max_dropped = 0.0;
  for (Eigen::Index i = 0; i < all.keypoints.xy.rows(); ++i) {
    const double scale = Scale(all.keypoints, i);
    if (i < offset) {
      max_dropped = std::max(max_dropped, scale);
    } else {
      min_kept = std::min(min_kept, scale);
    }
  }
  EXPECT_LE(max_dropped, min_kept * std::pow(2.0, 1.0 / 3.0));
}

TEST(ExtractSift, UprightKeypointsHaveOrientationZero) {
  SiftExtractionOptions options;
  options.upright = true;
  const SiftFeatures features = ExtractSift(Blobs({{{100, 100}, 3.0}, {{220, 140}, 4.0}}), options);
  ASSERT_GT(features.keypoints.size(), 0u);
  for (Eigen::Index i = 0; i < features.keypoints.affine.rows(); ++i) {
    EXPECT_EQ(features.keypoints.affine(i, 1), 0.0f);  // -scale sin(0)
    EXPECT_EQ(features.keypoints.affine(i, 2), 0.0f);
  }
}

TEST(ExtractSift, RefusesOptionsItDoesNotProvide) {
  SiftExtractionOptions options;
  options.estimate_affine_shape = true;
  EXPECT_THROW(ExtractSift(Blobs({}), options), Error);
  options = {};
  options.max_num_orientations = 0;
  EXPECT_THROW(ExtractSift(Blobs({}), options), Error);
  EXPECT_THROW(ExtractSift(Bitmap(), {}), Error);
}

}  // namespace
}  // namespace anchorloc
