#include "features/sift_extraction.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

extern "C" {
#include <vl/sift.h>
}

#include "image/bitmap_ops.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool SiftExtractionOptions::Check() const {
  CHECK_OPTION_GT(max_image_size, 0);
  CHECK_OPTION_GT(max_num_features, 0);
  CHECK_OPTION_GT(num_octaves, 0);
  CHECK_OPTION_GT(octave_resolution, 0);
  CHECK_OPTION_GT(peak_threshold, 0.0);
  CHECK_OPTION_GT(edge_threshold, 0.0);
  CHECK_OPTION_GT(max_num_orientations, 0);
  CHECK_OPTION_LE(max_num_orientations, 4);  // VLFeat finds at most 4
  CHECK_OPTION_EQ(estimate_affine_shape, false);
  CHECK_OPTION_EQ(domain_size_pooling, false);
  return true;
}

namespace {

// A keypoint before selection: position (COLMAP convention), scale (the
// Gaussian's sigma, px) and orientation (rad), and its descriptor.
struct Feature {
  float x, y, scale, orientation;
  std::array<uint8_t, 128> descriptor;
};

// VLFeat's 4 x 4 x 8 histogram in colmap's layout: the spatial bins as they
// are, each bin's 8 orientations from VLFeat's counter-clockwise order to
// colmap's (UBC's) clockwise one (bin 0 stays, bin k goes to 8 - k).
std::array<float, 128> ToColmapLayout(const float* vlfeat) {
  std::array<float, 128> colmap;
  for (int cell = 0; cell < 16; ++cell) {
    for (int k = 0; k < 8; ++k) colmap[8 * cell + (8 - k) % 8] = vlfeat[8 * cell + k];
  }
  return colmap;
}

// L1-root normalisation (the square roots of the histogram over its L1 norm:
// R. Arandjelovic and A. Zisserman, "Three things everyone should know to
// improve object retrieval", CVPR 2012), then colmap's byte encoding.
std::array<uint8_t, 128> EncodeDescriptor(const std::array<float, 128>& histogram) {
  float norm = 0.0f;
  for (const float value : histogram) norm += std::abs(value);
  std::array<uint8_t, 128> encoded;
  for (int k = 0; k < 128; ++k) {
    const float value = norm > 0.0f ? std::sqrt(histogram[k] / norm) : 0.0f;
    encoded[k] = static_cast<uint8_t>(std::clamp(std::round(512.0f * value), 0.0f, 255.0f));
  }
  return encoded;
}

}  // namespace

SiftFeatures ExtractSift(const Bitmap& bitmap, const SiftExtractionOptions& options) {
  ThrowIfInvalid(options, "SiftExtractionOptions");
  if (bitmap.width < 1 || bitmap.height < 1) ThrowError("ExtractSift: empty bitmap");
  Bitmap grey = ToGreyBitmap(bitmap);
  // Downscaled as colmap's reader does: the longer side to max_image_size.
  double scale_x = 1.0, scale_y = 1.0;
  if (std::max(grey.width, grey.height) > options.max_image_size) {
    const double scale =
        static_cast<double>(options.max_image_size) / std::max(grey.width, grey.height);
    const int width = std::max(1, static_cast<int>(grey.width * scale));
    const int height = std::max(1, static_cast<int>(grey.height * scale));
    scale_x = static_cast<double>(grey.width) / width;
    scale_y = static_cast<double>(grey.height) / height;
    grey = ResizeBilinear(grey, width, height);
  }

  const std::unique_ptr<VlSiftFilt, void (*)(VlSiftFilt*)> sift(
      vl_sift_new(grey.width, grey.height, options.num_octaves, options.octave_resolution,
                  options.first_octave),
      &vl_sift_delete);
  if (!sift) ThrowError("ExtractSift: VLFeat could not allocate its filter");
  vl_sift_set_peak_thresh(sift.get(), options.peak_threshold);
  vl_sift_set_edge_thresh(sift.get(), options.edge_threshold);

  // The features of each scale level (VLFeat's keypoints come level by
  // level within an octave), and how many keypoints each had before
  // orientations.
  std::vector<std::vector<Feature>> levels;
  std::vector<int> level_num_keypoints;
  std::vector<float> pixels(grey.data.size());
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = grey.data[i] / 255.0f;
  for (bool first = true;; first = false) {
    const int status = first ? vl_sift_process_first_octave(sift.get(), pixels.data())
                             : vl_sift_process_next_octave(sift.get());
    if (status != VL_ERR_OK) break;  // VL_ERR_EOF: no octave left
    vl_sift_detect(sift.get());
    const VlSiftKeypoint* keypoints = vl_sift_get_keypoints(sift.get());
    const int num_keypoints = vl_sift_get_nkeypoints(sift.get());
    int level = -1000;
    for (int i = 0; i < num_keypoints; ++i) {
      const VlSiftKeypoint& keypoint = keypoints[i];
      if (keypoint.is != level) {
        level = keypoint.is;
        levels.emplace_back();
        level_num_keypoints.push_back(0);
      }
      ++level_num_keypoints.back();
      double angles[4] = {0.0, 0.0, 0.0, 0.0};
      const int num_angles =
          options.upright ? 1 : vl_sift_calc_keypoint_orientations(sift.get(), angles, &keypoint);
      for (int o = 0; o < std::min(num_angles, options.max_num_orientations); ++o) {
        float histogram[128];
        vl_sift_calc_keypoint_descriptor(sift.get(), histogram, &keypoint, angles[o]);
        levels.back().push_back({keypoint.x + 0.5f, keypoint.y + 0.5f, keypoint.sigma,
                                 static_cast<float>(angles[o]),
                                 EncodeDescriptor(ToColmapLayout(histogram))});
      }
    }
  }

  // The coarsest levels, up to and including the one that takes the count
  // past max_num_features.
  size_t first_kept = 0;
  int num_counted = 0;
  for (size_t i = levels.size(); i-- > 0;) {
    num_counted += level_num_keypoints[i];
    if (num_counted > options.max_num_features) {
      first_kept = i;
      break;
    }
  }
  size_t num_kept = 0;
  for (size_t i = first_kept; i < levels.size(); ++i) num_kept += levels[i].size();

  SiftFeatures features;
  features.keypoints.xy.resize(static_cast<Eigen::Index>(num_kept), 2);
  features.keypoints.affine.resize(static_cast<Eigen::Index>(num_kept), 4);
  features.descriptors.resize(static_cast<Eigen::Index>(num_kept), 128);
  Eigen::Index row = 0;
  for (size_t i = first_kept; i < levels.size(); ++i) {
    for (const Feature& feature : levels[i]) {
      // colmap's affine shape: scale times the rotation by the orientation,
      // then the downscaling undone per axis.
      const float scale_cos = feature.scale * std::cos(feature.orientation);
      const float scale_sin = feature.scale * std::sin(feature.orientation);
      features.keypoints.xy.row(row) << static_cast<float>(feature.x * scale_x),
          static_cast<float>(feature.y * scale_y);
      features.keypoints.affine.row(row) << static_cast<float>(scale_cos * scale_x),
          static_cast<float>(-scale_sin * scale_y), static_cast<float>(scale_sin * scale_x),
          static_cast<float>(scale_cos * scale_y);
      for (int k = 0; k < 128; ++k) features.descriptors(row, k) = feature.descriptor[k];
      ++row;
    }
  }
  return features;
}

}  // namespace anchorloc
