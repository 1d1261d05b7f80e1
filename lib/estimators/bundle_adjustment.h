// Bundle adjustment of a Reconstruction with Ceres: what is optimized
// (BundleAdjustmentConfig) is kept apart from how (BundleAdjustmentOptions).
//
// The main use is registering new frames against a frozen reference model:
// reference poses, intrinsics and points constant, query poses and the points
// they triangulate free. Constant values are never written: constant poses
// are copied into the cost functions, constant points and intrinsics are
// constant Ceres blocks, so they stay bit-identical.
// Algorithm: Triggs et al., "Bundle Adjustment - A Modern Synthesis", Vision
// Algorithms 1999; problem setup after COLMAP 3.8 src/optim/bundle_adjustment.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "scene/reconstruction.h"
#include "util/types.h"

namespace ceres {
class Problem;
class LossFunction;
}  // namespace ceres

namespace anchorloc {

// How the problem is solved.
struct BundleAdjustmentOptions {
  // Robust loss on each observation's squared pixel residual.
  enum class LossFunctionType { kTrivial, kSoftL1, kCauchy, kHuber };
  LossFunctionType loss_function_type = LossFunctionType::kTrivial;

  // Residual in pixels at which the robust loss starts to down-weight.
  double loss_function_scale = 1.0;

  // Ceres linear solver. kAuto: DENSE_SCHUR up to max_num_images_dense_schur
  // variable poses, SPARSE_SCHUR up to max_num_images_sparse_schur (when
  // Ceres has a sparse library), ITERATIVE_SCHUR with SCHUR_JACOBI beyond.
  enum class LinearSolverType { kAuto, kDenseSchur, kSparseSchur, kIterativeSchur };
  LinearSolverType linear_solver_type = LinearSolverType::kAuto;
  int max_num_images_dense_schur = 50;     // variable poses
  int max_num_images_sparse_schur = 1000;  // variable poses

  // Weight of the observations of variable points against those of constant
  // points (a factor on their robustified squared residuals; 1: equal).
  double variable_point_weight = 1.0;

  // Maximum Levenberg-Marquardt iterations.
  int max_num_iterations = 100;
  // Observations of an explicit point in images outside the config enter
  // with constant poses: at most this many per point, the first in track
  // order (< 0: all). Bounds a windowed adjustment's cost when its points have
  // long tracks behind the window.
  int max_outside_observations_per_point = -1;

  // Maximum conjugate-gradient iterations of ITERATIVE_SCHUR per step.
  int max_linear_solver_iterations = 200;

  // Ceres convergence tolerances (relative cost change, max-norm of the
  // projected gradient, relative step size); unitless.
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  // Stop once, for two iterations in a row, no variable pose has moved its
  // centre by more than this fraction of the median depth of its points, nor
  // turned by more than this many radians (0: off). Weakly constrained points
  // drifting along their rays keep the cost changing long after the poses
  // have settled; this watches the poses alone (1e-5: about 0.01 px of image
  // motion at a focal length of 1,000 px).
  double pose_change_tolerance = 0.0;

  // Threads for Jacobian evaluation and linear solves; <= 0 means all cores.
  // Problems below min_num_residuals_for_multi_threading scalar residuals use
  // one thread (threading overhead dominates small problems), and so do
  // DENSE_SCHUR problems: Ceres locks a cell of the dense reduced camera
  // matrix for every update, and with a few dozen poses the threads contend
  // for the same cells (the final adjustment of 40 real frames took 20%
  // longer on 2 threads than on 1, at twice the CPU time).
  int num_threads = -1;
  int min_num_residuals_for_multi_threading = 50000;

  // Parameter groups refined for cameras whose intrinsics the config makes
  // variable (all other cameras are constant).
  bool refine_focal_length = true;
  bool refine_principal_point = false;
  bool refine_extra_params = true;

  // Log Ceres' brief report with glog (INFO) after each solve.
  bool print_summary = false;

  // True if scale > 0, iteration counts >= 1, tolerances >= 0 and the image
  // thresholds are >= 0 and ordered.
  bool Check() const;
};

// What is optimized. Images are added with variable poses by default;
// intrinsics are constant unless SetVariableIntrinsics. Points observed by
// added images are included automatically: variable if all their
// observations are in added images, otherwise constant (so that images
// outside the config keep agreeing with them), unless listed explicitly.
class BundleAdjustmentConfig {
 public:
  // Images whose observations enter the problem.
  void AddImage(image_t image_id);
  bool HasImage(image_t image_id) const;
  // Also clears the image's constant-pose flag.
  void RemoveImage(image_t image_id);

  // Fixes or frees the pose of an added image; throws anchorloc::Error if the
  // image was not added.
  void SetConstantCamPose(image_t image_id);
  void SetVariableCamPose(image_t image_id);
  bool HasConstantCamPose(image_t image_id) const;
  // Holds components (0, 1, 2) of a variable pose's translation, as colmap
  // does to fix the scale of a two-view start; throws anchorloc::Error if the
  // image was not added or an index is not 0, 1 or 2.
  void SetConstantCamTranslationComponents(image_t image_id, const std::vector<int>& indices);
  // The held components of the image's translation (empty: none).
  std::vector<int> ConstantCamTranslationComponents(image_t image_id) const;

  // Intrinsics are constant by default; a variable camera refines the groups
  // that BundleAdjustmentOptions::refine_* select.
  void SetVariableIntrinsics(camera_t camera_id);
  void SetConstantIntrinsics(camera_t camera_id);
  bool HasConstantIntrinsics(camera_t camera_id) const;

  // Explicit points. A variable point gets all its observations, those in
  // images outside the config as constant-pose residuals (up to
  // BundleAdjustmentOptions::max_outside_observations_per_point); a constant
  // point is never modified. Each call overrides the other's status.
  void AddVariablePoint(point3D_t point3D_id);
  void SetConstantPoint(point3D_t point3D_id);
  bool HasVariablePoint(point3D_t point3D_id) const;
  bool HasConstantPoint(point3D_t point3D_id) const;
  void RemovePoint(point3D_t point3D_id);

  // Each observation's keypoint position noise, in units of the loss's
  // pixels: its residual is divided by sigma(image_id, point2D_idx) (> 0).
  // Unset: 1 for every observation.
  using ObservationSigma = std::function<double(image_t image_id, point2D_t point2D_idx)>;
  void SetObservationSigma(ObservationSigma sigma) { observation_sigma_ = std::move(sigma); }
  const ObservationSigma& GetObservationSigma() const { return observation_sigma_; }

  const std::set<image_t>& Images() const { return image_ids_; }
  const std::set<image_t>& ConstantCamPoses() const { return constant_poses_; }
  const std::set<camera_t>& VariableIntrinsics() const { return variable_intrinsics_; }
  const std::set<point3D_t>& VariablePoints() const { return variable_points_; }
  const std::set<point3D_t>& ConstantPoints() const { return constant_points_; }

 private:
  std::set<image_t> image_ids_;
  std::set<image_t> constant_poses_;
  std::map<image_t, std::vector<int>> constant_translation_components_;
  std::set<camera_t> variable_intrinsics_;
  std::set<point3D_t> variable_points_;
  std::set<point3D_t> constant_points_;
  ObservationSigma observation_sigma_;
};

// Outcome of one BundleAdjuster::Solve.
struct BundleAdjustmentSummary {
  enum class Termination { kNotSolved, kConvergence, kNoConvergence, kFailure };
  Termination termination = Termination::kNotSolved;
  std::string message;  // Ceres' termination message or why nothing ran

  // Ceres cost: half the sum of robustified squared residuals (pixels^2).
  double initial_cost = 0.0;
  double final_cost = 0.0;

  // sqrt(mean over observations of the squared residual norm), in pixels
  // (over the observation's sigma where the config sets them), without the
  // robust loss, over the observations in the problem.
  double initial_rms_error_px = 0.0;
  double final_rms_error_px = 0.0;

  size_t num_observations = 0;               // residual blocks
  size_t num_residuals = 0;                  // scalar residuals (2 per observation)
  size_t num_parameter_blocks = 0;           // constant blocks included
  size_t num_constant_parameter_blocks = 0;  // points and intrinsics
  size_t num_variable_poses = 0;             // two blocks each
  size_t num_variable_points = 0;
  size_t num_constant_points = 0;
  size_t num_variable_cameras = 0;
  size_t num_constant_cameras = 0;
  int num_iterations = 0;
  double solve_time_s = 0.0;

  // True if Ceres ran and returned a usable solution (converged or hit the
  // iteration limit) with a finite cost.
  bool IsUsable() const;

  // One line with the numbers above.
  std::string BriefReport() const;
};

// Builds the Ceres problem for a config and solves it in place.
class BundleAdjuster {
 public:
  // Throws anchorloc::Error if options.Check() fails.
  BundleAdjuster(const BundleAdjustmentOptions& options, const BundleAdjustmentConfig& config);
  ~BundleAdjuster();

  // Sets up and solves, writing refined poses (re-normalized), points and
  // intrinsics into `reconstruction`. Observations whose pose, point and
  // intrinsics are all constant are left out (they cannot change anything).
  // Returns a kNotSolved summary if nothing is variable. Throws
  // anchorloc::Error for unknown ids, unsupported models or wrong parameter
  // counts.
  BundleAdjustmentSummary Solve(Reconstruction* reconstruction);

  // The problem of the last Solve (nullptr before), for inspection.
  const ceres::Problem* problem() const { return problem_.get(); }

 private:
  // Whether a point is constant in this solve (explicit status first, then
  // "observed by an image outside the config"); cached per solve.
  bool IsPointConstant(point3D_t point3D_id, const Reconstruction& reconstruction);
  // Whether a camera's intrinsics are constant in this solve.
  bool IsIntrinsicsConstant(const Camera& camera) const;
  // Adds one observation's residual unless all its blocks are constant.
  void AddObservation(Image* image, bool constant_pose, point2D_t point2D_idx,
                      Reconstruction* reconstruction);
  // Constant blocks and manifolds, after all residuals are in.
  void ParameterizeProblem(Reconstruction* reconstruction);
  // A new problem with every observation the config brings in: those of its
  // images, then those of its explicit points in images outside it (their
  // poses constant); parameterized.
  void BuildProblem(Reconstruction* reconstruction);
  void AddImageObservations(Reconstruction* reconstruction);
  void AddOutsideObservations(Reconstruction* reconstruction);
  // The summary's counts of what the built problem holds.
  BundleAdjustmentSummary DescribeProblem(const Reconstruction& reconstruction) const;

  const BundleAdjustmentOptions options_;
  const BundleAdjustmentConfig config_;
  std::unique_ptr<ceres::LossFunction> loss_function_;
  // loss_function_ scaled by variable_point_weight (null when it is 1).
  std::unique_ptr<ceres::LossFunction> variable_point_loss_;
  std::unique_ptr<ceres::Problem> problem_;
  // Per-solve state.
  std::unordered_map<point3D_t, bool> point_is_constant_;
  std::set<point3D_t> constant_points_in_problem_;
  std::set<point3D_t> variable_points_in_problem_;
  std::set<camera_t> cameras_in_problem_;
  std::set<image_t> variable_poses_in_problem_;
  size_t num_observations_ = 0;
};

// Convenience: BundleAdjuster(options, config).Solve(reconstruction).
BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentOptions& options,
                                     const BundleAdjustmentConfig& config,
                                     Reconstruction* reconstruction);

}  // namespace anchorloc
