// SIFT features as colmap 3.8 extracts them on the CPU (VLFeat's detector
// and descriptor: D. G. Lowe, "Distinctive image features from scale-invariant
// keypoints", IJCV 60(2), 2004; A. Vedaldi and B. Fulkerson, VLFeat, 2008),
// with colmap's options, level selection, descriptor layout and encoding, so
// the features match those `colmap feature_extractor` writes to a database.
#pragma once

#include "image/bitmap.h"
#include "scene/feature_types.h"

namespace anchorloc {

// colmap's SiftExtraction options that its CPU extractor uses, under their
// colmap names and with colmap's defaults.
struct SiftExtractionOptions {
  // Images with a side longer than this (px) are downscaled (bilinear) to it
  // first and their keypoints scaled back to the image's pixels.
  int max_image_size = 3200;
  // Keypoints kept: whole scale levels, the coarsest first, until one takes
  // the count (of keypoints before orientations) past this; that level is
  // kept too (colmap's rule, so a few more may be kept).
  int max_num_features = 8192;
  // The first octave (-1: the image upsampled to twice its size), the number of octaves
  // and the levels per octave of the scale space.
  int first_octave = -1;
  int num_octaves = 4;
  int octave_resolution = 3;
  // Detection thresholds: the difference of Gaussians' peak (grey levels in
  // [0, 1]) and the edge response (ratio of principal curvatures).
  double peak_threshold = 0.02 / 3.0;
  double edge_threshold = 10.0;
  // Orientations per keypoint (each a keypoint), at most; upright: one, 0.
  int max_num_orientations = 2;
  bool upright = false;
  // colmap's covariant (affine, domain-size pooled) extraction is not
  // provided: both must stay false.
  bool estimate_affine_shape = false;
  bool domain_size_pooling = false;
  bool Check() const;
};

// Keypoints (COLMAP's pixel convention: the top-left corner of the image is
// (0, 0); affine shape scale * rotation(orientation)) and descriptors (VLFeat's
// histograms reordered to colmap's layout, L1-root normalised, times 512,
// rounded and clamped to [0, 255]), in colmap's order: scale level by level
// from the finest kept, keypoints of a level in VLFeat's order.
struct SiftFeatures {
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors;
};

// Extracts SIFT from an 8-bit grey or RGB bitmap (RGB turned grey with
// Rec. 709 weights, rounded, as colmap's image reader does). Throws
// anchorloc::Error for invalid options or an empty bitmap.
SiftFeatures ExtractSift(const Bitmap& bitmap, const SiftExtractionOptions& options);

}  // namespace anchorloc
