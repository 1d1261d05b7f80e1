// Exhaustive (brute-force) SIFT descriptor matching with the semantics of
// COLMAP 3.8's CPU matcher (Lowe's ratio test, Lowe 2004, "Distinctive Image
// Features from Scale-Invariant Keypoints", IJCV 60(2); a maximum descriptor
// distance; optional cross check), computed as blocked float GEMM.
#pragma once

#include <functional>

#include <Eigen/Core>

#include "features/types.h"

namespace anchorloc {

// Options of descriptor matching. Distances are angles between the unit
// descriptor vectors, acos(dot / 512^2), in radians.
struct FeatureMatchingOptions {
  // Maximum ratio of best to second-best distance (Lowe's ratio test).
  double max_ratio = 0.8;
  // Maximum distance (radians) of a match to its best neighbour.
  double max_distance = 0.7;
  // Keep a match only if it is also the best one (passing both tests) in the
  // other direction.
  bool cross_check = true;
  // Worker threads; <= 0 uses all hardware threads.
  int num_threads = -1;

  // True if 0 < max_ratio <= 1 and max_distance > 0.
  bool Check() const;
};

// Angle (radians) between two descriptors whose uint8 dot product is `dot`,
// as COLMAP computes it: acos(min(dot / 512^2, 1)) in float.
float DescriptorDistanceFromDot(float dot);

// True if the best neighbour (dot product best_dot > 0) passes the distance
// threshold and the ratio test against the second best (second_dot; 0 if none).
bool PassesMatchTests(float best_dot, float second_dot, float max_ratio, float max_distance);

// Integer dot product of two 128-byte descriptors.
int DescriptorDot(const uint8_t* descriptor1, const uint8_t* descriptor2);

// Similarities (dot products) of the rows [row_begin, row_begin + rows()) of
// descriptors1 with the columns [col_begin, col_begin + cols()) of
// descriptors2, handed to a TileFilter.
using SimilarityTile =
    Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

// Sets to 0 the similarities of pairs a geometric constraint rules out (a
// pair with similarity 0 is never a neighbour). Called concurrently from the
// worker threads, so it must only read shared state.
using TileFilter =
    std::function<void(Eigen::Index row_begin, Eigen::Index col_begin, SimilarityTile tile)>;

// Matches every descriptor of image 1 to its nearest neighbour in image 2
// (largest dot product) and keeps it if it passes the tests in `options`:
// exactly the matches of COLMAP's brute-force CPU matcher, in increasing
// point2D_idx1. Throws anchorloc::Error if options.Check() fails or the
// descriptors do not have kSiftDescriptorDim columns.
std::vector<FeatureMatch> MatchDescriptors(const FeatureDescriptors& descriptors1,
                                           const FeatureDescriptors& descriptors2,
                                           const FeatureMatchingOptions& options);

// MatchDescriptors where `filter` (if not empty) first removes the pairs a
// geometric prior excludes, as COLMAP's guided matcher does.
// @param filter  zeroes excluded pairs of each tile; see TileFilter.
// @return matches in increasing point2D_idx1.
std::vector<FeatureMatch> MatchDescriptorsFiltered(const FeatureDescriptors& descriptors1,
                                                   const FeatureDescriptors& descriptors2,
                                                   const FeatureMatchingOptions& options,
                                                   const TileFilter& filter);

}  // namespace anchorloc
