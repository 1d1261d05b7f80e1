// Bundle adjustment of registered query frames against a frozen reference:
// the poses of the chosen frames and the points that are not frozen are
// refined; every other pose, every intrinsic and every frozen point is
// constant (Ceres constant blocks: bit-identical), as the paper prescribes
// (Taira et al., Sec. 2.1 and 2.2). Afterwards observations of the adjusted
// frames that reproject badly are unlinked.
#pragma once

#include <functional>
#include <vector>

#include "estimators/bundle_adjustment.h"
#include "scene/reconstruction.h"
#include "sfm/feature_cache.h"
#include "util/types.h"

namespace anchorloc {

struct RegistrationBundleOptions {
  // How Ceres solves; the loss is robust (Cauchy, 1 px) by default.
  BundleAdjustmentOptions solver;
  // Observations of the adjusted frames with a larger reprojection error
  // (pixels) are unlinked after the solve; new points left with fewer than
  // two observations are deleted.
  double max_reproj_error_px = 4.0;
  // Each observation's residual divided by its keypoint's position noise:
  // sigma^2 proportional to keypoint_sigma_floor^2 + s^2, s its scale over the
  // image's median (FeatureCache::RelativeKeypointScales), 1 at s = 1. A DoG
  // keypoint is located to a fraction of its scale (Zeisl et al.,
  // "Estimation of Location Uncertainty for Scale Invariant Feature Points",
  // BMVC 2009); the reference's own residuals on the Strecha scenes grow so,
  // with a floor of 0.7 median scales (fountain-P11: 0.16 px at s = 0.7, 0.24
  // at 1.1, 0.56 above 3; docs/benchmark.md section 4, session 31). Needs the
  // keypoints (AdjustRegisteredFrames' `features`).
  bool weight_by_keypoint_scale = true;
  double keypoint_sigma_floor = 0.7;

  RegistrationBundleOptions() {
    solver.loss_function_type = BundleAdjustmentOptions::LossFunctionType::kCauchy;
    solver.loss_function_scale = 1.0;
    solver.max_num_iterations = 50;
    // Registration refines poses that start close to the optimum; a relative
    // cost change of 1e-6 is far below the pixel noise (COLMAP's mapper uses
    // the same for its local adjustments).
    solver.function_tolerance = 1e-6;
    // The poses settled (docs/benchmark.md section 4, session 24: the final
    // adjustment of the drive went on for 20 iterations in which no pose moved
    // more than 0.1 mm while its far points crept along their rays).
    solver.pose_change_tolerance = 1e-5;
  }
  bool Check() const;
};

struct RegistrationBundleSummary {
  BundleAdjustmentSummary solve;
  size_t num_filtered_observations = 0;
  size_t num_deleted_points = 0;
};

// Adjusts the poses of `image_ids` (all registered) and the points they
// observe for which is_frozen_point is false; frozen points are constant, and
// observations of the free points in other images enter with constant poses.
// Throws anchorloc::Error if an image is missing or the options are invalid.
// Cameras in `variable_cameras` get refined intrinsics (the groups that
// options.solver.refine_* select); the caller must not list a camera that a
// reference image uses. With options.weight_by_keypoint_scale, `features`
// (the database's keypoints of every image the problem holds) weighs each
// observation; null: all alike.
RegistrationBundleSummary AdjustRegisteredFrames(
    Reconstruction* reconstruction, const std::vector<image_t>& image_ids,
    const std::function<bool(point3D_t)>& is_frozen_point, const RegistrationBundleOptions& options,
    const std::vector<camera_t>& variable_cameras = {}, FeatureCache* features = nullptr);

// Unlinks observations in `image_ids` whose reprojection error exceeds
// max_error_px and deletes non-frozen points left with fewer than two
// observations. Returns (unlinked observations, deleted points).
std::pair<size_t, size_t> FilterObservations(Reconstruction* reconstruction,
                                             const std::vector<image_t>& image_ids,
                                             const std::function<bool(point3D_t)>& is_frozen_point,
                                             double max_error_px);

}  // namespace anchorloc
