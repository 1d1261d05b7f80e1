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
#include "util/types.h"

namespace anchorloc {

struct RegistrationBundleOptions {
  // How Ceres solves; the loss is robust (Cauchy, 1 px) by default.
  BundleAdjustmentOptions solver;
  // Observations of the adjusted frames with a larger reprojection error
  // (pixels) are unlinked after the solve; new points left with fewer than
  // two observations are deleted.
  double max_reproj_error_px = 4.0;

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
// reference image uses. observation_sigma (if set) weighs each observation
// (BundleAdjustmentConfig::SetObservationSigma).
RegistrationBundleSummary AdjustRegisteredFrames(
    Reconstruction* reconstruction, const std::vector<image_t>& image_ids,
    const std::function<bool(point3D_t)>& is_frozen_point, const RegistrationBundleOptions& options,
    const std::vector<camera_t>& variable_cameras = {},
    const BundleAdjustmentConfig::ObservationSigma& observation_sigma = {});

// Unlinks observations in `image_ids` whose reprojection error exceeds
// max_error_px and deletes non-frozen points left with fewer than two
// observations. Returns (unlinked observations, deleted points).
std::pair<size_t, size_t> FilterObservations(Reconstruction* reconstruction,
                                             const std::vector<image_t>& image_ids,
                                             const std::function<bool(point3D_t)>& is_frozen_point,
                                             double max_error_px);

}  // namespace anchorloc
