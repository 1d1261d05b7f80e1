#include "estimators/bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <thread>
#include <vector>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include "estimators/cost_functions.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

std::unique_ptr<ceres::LossFunction> CreateLossFunction(const BundleAdjustmentOptions& options) {
  using Type = BundleAdjustmentOptions::LossFunctionType;
  switch (options.loss_function_type) {
    case Type::kTrivial:
      // Ceres treats a null loss as the squared loss, without the per-residual
      // virtual call.
      return nullptr;
    case Type::kSoftL1: return std::make_unique<ceres::SoftLOneLoss>(options.loss_function_scale);
    case Type::kCauchy: return std::make_unique<ceres::CauchyLoss>(options.loss_function_scale);
    case Type::kHuber: return std::make_unique<ceres::HuberLoss>(options.loss_function_scale);
  }
  LOG(FATAL) << "unknown loss function type";
  return nullptr;
}

// Indices of the camera parameters that options keep fixed for a variable
// camera, sorted and unique.
std::vector<int> FixedParamIndices(const Camera& camera, const BundleAdjustmentOptions& options) {
  std::vector<int> fixed;
  auto append = [&fixed](const std::vector<size_t>& indices) {
    for (const size_t index : indices) fixed.push_back(static_cast<int>(index));
  };
  if (!options.refine_focal_length) append(camera.FocalLengthIdxs());
  if (!options.refine_principal_point) append(camera.PrincipalPointIdxs());
  if (!options.refine_extra_params) append(camera.ExtraParamsIdxs());
  std::sort(fixed.begin(), fixed.end());
  fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
  return fixed;
}

void ValidateCamera(const Camera& camera) {
  const int model_id = static_cast<int>(camera.model_id);
  if (!IsSupportedCameraModel(model_id)) {
    ThrowUnsupportedCameraModel(model_id);
  }
  if (!camera.HasValidParams()) {
    ThrowError("BundleAdjuster: camera ", camera.camera_id, " (", CameraModelName(camera.model_id),
               ") has ", camera.params.size(), " parameters; the model needs ",
               CameraModelNumParams(camera.model_id));
  }
}

// sqrt(sum of squared residuals / number of 2D observations), no loss.
double RmsReprojectionError(ceres::Problem* problem) {
  ceres::Problem::EvaluateOptions evaluate_options;
  evaluate_options.apply_loss_function = false;
  evaluate_options.num_threads = 1;
  std::vector<double> residuals;
  double cost = 0.0;
  if (!problem->Evaluate(evaluate_options, &cost, &residuals, nullptr, nullptr) ||
      residuals.empty()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double sum = 0.0;
  for (const double residual : residuals) sum += residual * residual;
  return std::sqrt(sum / (residuals.size() / 2));
}

BundleAdjustmentSummary::Termination ConvertTermination(ceres::TerminationType type) {
  using Termination = BundleAdjustmentSummary::Termination;
  switch (type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS: return Termination::kConvergence;
    case ceres::NO_CONVERGENCE: return Termination::kNoConvergence;
    case ceres::FAILURE:
    case ceres::USER_FAILURE: return Termination::kFailure;
  }
  return Termination::kFailure;
}

const char* TerminationName(BundleAdjustmentSummary::Termination termination) {
  using Termination = BundleAdjustmentSummary::Termination;
  switch (termination) {
    case Termination::kNotSolved: return "not solved";
    case Termination::kConvergence: return "convergence";
    case Termination::kNoConvergence: return "no convergence";
    case Termination::kFailure: return "failure";
  }
  return "unknown";
}

// Ends the solve once, for two iterations in a row, every watched pose has
// moved its centre by at most tolerance x its scale and turned by at most
// tolerance radians. The poses' storage must be kept current
// (Solver::Options::update_state_every_iteration).
class PoseChangeCallback : public ceres::IterationCallback {
 public:
  PoseChangeCallback(std::vector<const Rigid3d*> poses, std::vector<double> scales,
                     double tolerance)
      : poses_(std::move(poses)), scales_(std::move(scales)), tolerance_(tolerance) {
    for (const Rigid3d* pose : poses_) last_.push_back(*pose);
  }

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& iteration) override {
    if (!iteration.step_is_successful) return ceres::SOLVER_CONTINUE;
    bool settled = true;
    for (size_t i = 0; i < poses_.size(); ++i) {
      const Rigid3d& pose = *poses_[i];
      const double moved = (ProjectionCenter(pose) - ProjectionCenter(last_[i])).norm();
      const double turned =
          pose.rotation.normalized().angularDistance(last_[i].rotation.normalized());
      settled = settled && moved <= tolerance_ * scales_[i] && turned <= tolerance_;
      last_[i] = pose;
    }
    num_settled_ = settled ? num_settled_ + 1 : 0;
    return num_settled_ >= 2 ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::vector<const Rigid3d*> poses_;
  const std::vector<double> scales_;  // per pose: median depth of its points
  const double tolerance_;
  std::vector<Rigid3d> last_;
  int num_settled_ = 0;
};

// Ceres' options for a problem with `num_variable_poses` free poses and
// `num_residuals` residuals: the linear solver kAuto picks by the number of
// poses (dense Schur, sparse Schur if Ceres has sparse algebra, else
// iterative Schur), one thread below min_num_residuals_for_multi_threading.
ceres::Solver::Options MakeSolverOptions(const BundleAdjustmentOptions& options,
                                         size_t num_variable_poses, int num_residuals) {
  ceres::Solver::Options solver_options;
  solver_options.max_num_iterations = options.max_num_iterations;
  solver_options.max_linear_solver_iterations = options.max_linear_solver_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.logging_type = ceres::SILENT;

  using Solver = BundleAdjustmentOptions::LinearSolverType;
  Solver solver = options.linear_solver_type;
  const bool has_sparse = solver_options.sparse_linear_algebra_library_type != ceres::NO_SPARSE;
  if (solver == Solver::kAuto) {
    if (num_variable_poses <= static_cast<size_t>(options.max_num_images_dense_schur)) {
      solver = Solver::kDenseSchur;
    } else if (num_variable_poses <= static_cast<size_t>(options.max_num_images_sparse_schur) &&
               has_sparse) {
      solver = Solver::kSparseSchur;
    } else {
      solver = Solver::kIterativeSchur;
    }
  }
  switch (solver) {
    case Solver::kAuto:
    case Solver::kDenseSchur: solver_options.linear_solver_type = ceres::DENSE_SCHUR; break;
    case Solver::kSparseSchur: solver_options.linear_solver_type = ceres::SPARSE_SCHUR; break;
    case Solver::kIterativeSchur:
      solver_options.linear_solver_type = ceres::ITERATIVE_SCHUR;
      solver_options.preconditioner_type = ceres::SCHUR_JACOBI;
      break;
  }

  int num_threads = options.num_threads;
  if (num_threads <= 0) {
    num_threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  }
  if (num_residuals < options.min_num_residuals_for_multi_threading ||
      solver_options.linear_solver_type == ceres::DENSE_SCHUR) {
    num_threads = 1;
  }
  solver_options.num_threads = num_threads;

  std::string solver_error;
  if (!solver_options.IsValid(&solver_error)) {
    ThrowError("BundleAdjuster: invalid Ceres options: ", solver_error);
  }
  return solver_options;
}

// The outcome of ceres::Solve in `summary`.
void CopyCeresSummary(const ceres::Solver::Summary& ceres_summary,
                      BundleAdjustmentSummary* summary) {
  summary->termination = ConvertTermination(ceres_summary.termination_type);
  summary->message = ceres_summary.message;
  summary->initial_cost = ceres_summary.initial_cost;
  summary->final_cost = ceres_summary.final_cost;
  // Ceres lists the initial evaluation as iteration 0.
  summary->num_iterations = std::max(0, static_cast<int>(ceres_summary.iterations.size()) - 1);
  summary->solve_time_s = ceres_summary.total_time_in_seconds;
}

}  // namespace

bool BundleAdjustmentOptions::Check() const {
  CHECK_OPTION_GT(loss_function_scale, 0.0);
  CHECK_OPTION_GT(variable_point_weight, 0.0);
  CHECK_OPTION_GE(max_num_images_dense_schur, 0);
  CHECK_OPTION_GE(max_num_images_sparse_schur, max_num_images_dense_schur);
  CHECK_OPTION_GE(max_num_iterations, 1);
  CHECK_OPTION_GE(max_linear_solver_iterations, 1);
  CHECK_OPTION_GE(function_tolerance, 0.0);
  CHECK_OPTION_GE(gradient_tolerance, 0.0);
  CHECK_OPTION_GE(parameter_tolerance, 0.0);
  CHECK_OPTION_GE(pose_change_tolerance, 0.0);
  CHECK_OPTION_GE(min_num_residuals_for_multi_threading, 0);
  return true;
}

// ---------------------------------------------------------------------------
// BundleAdjustmentConfig

void BundleAdjustmentConfig::AddImage(image_t image_id) { image_ids_.insert(image_id); }

bool BundleAdjustmentConfig::HasImage(image_t image_id) const {
  return image_ids_.count(image_id) > 0;
}

void BundleAdjustmentConfig::RemoveImage(image_t image_id) {
  image_ids_.erase(image_id);
  constant_poses_.erase(image_id);
  constant_translation_components_.erase(image_id);
}

void BundleAdjustmentConfig::SetConstantCamPose(image_t image_id) {
  if (!HasImage(image_id)) {
    ThrowError("BundleAdjustmentConfig: SetConstantCamPose(", image_id, ") before AddImage(",
               image_id, ")");
  }
  constant_poses_.insert(image_id);
}

void BundleAdjustmentConfig::SetVariableCamPose(image_t image_id) {
  if (!HasImage(image_id)) {
    ThrowError("BundleAdjustmentConfig: SetVariableCamPose(", image_id, ") before AddImage(",
               image_id, ")");
  }
  constant_poses_.erase(image_id);
}

bool BundleAdjustmentConfig::HasConstantCamPose(image_t image_id) const {
  return constant_poses_.count(image_id) > 0;
}

void BundleAdjustmentConfig::SetConstantCamTranslationComponents(image_t image_id,
                                                                 const std::vector<int>& indices) {
  if (!HasImage(image_id)) {
    ThrowError("BundleAdjustmentConfig: SetConstantCamTranslationComponents(", image_id,
               ") before AddImage(", image_id, ")");
  }
  std::vector<int> sorted = indices;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  for (const int index : sorted) {
    if (index < 0 || index > 2) {
      ThrowError("BundleAdjustmentConfig: translation component ", index, " of image ", image_id,
                 " is not 0, 1 or 2");
    }
  }
  constant_translation_components_[image_id] = std::move(sorted);
}

std::vector<int> BundleAdjustmentConfig::ConstantCamTranslationComponents(image_t image_id) const {
  const auto it = constant_translation_components_.find(image_id);
  return it == constant_translation_components_.end() ? std::vector<int>() : it->second;
}

void BundleAdjustmentConfig::SetVariableIntrinsics(camera_t camera_id) {
  variable_intrinsics_.insert(camera_id);
}

void BundleAdjustmentConfig::SetConstantIntrinsics(camera_t camera_id) {
  variable_intrinsics_.erase(camera_id);
}

bool BundleAdjustmentConfig::HasConstantIntrinsics(camera_t camera_id) const {
  return variable_intrinsics_.count(camera_id) == 0;
}

void BundleAdjustmentConfig::AddVariablePoint(point3D_t point3D_id) {
  constant_points_.erase(point3D_id);
  variable_points_.insert(point3D_id);
}

void BundleAdjustmentConfig::SetConstantPoint(point3D_t point3D_id) {
  variable_points_.erase(point3D_id);
  constant_points_.insert(point3D_id);
}

bool BundleAdjustmentConfig::HasVariablePoint(point3D_t point3D_id) const {
  return variable_points_.count(point3D_id) > 0;
}

bool BundleAdjustmentConfig::HasConstantPoint(point3D_t point3D_id) const {
  return constant_points_.count(point3D_id) > 0;
}

void BundleAdjustmentConfig::RemovePoint(point3D_t point3D_id) {
  variable_points_.erase(point3D_id);
  constant_points_.erase(point3D_id);
}

// ---------------------------------------------------------------------------
// BundleAdjustmentSummary

bool BundleAdjustmentSummary::IsUsable() const {
  return (termination == Termination::kConvergence || termination == Termination::kNoConvergence) &&
         num_residuals > 0 && std::isfinite(final_cost);
}

std::string BundleAdjustmentSummary::BriefReport() const {
  return StrCat("bundle adjustment: ", TerminationName(termination), " after ", num_iterations,
                " iterations (", solve_time_s, " s); ", num_observations, " observations, ",
                num_parameter_blocks, " parameter blocks (", num_constant_parameter_blocks,
                " constant); variable poses/points/cameras ", num_variable_poses, "/",
                num_variable_points, "/", num_variable_cameras, ", constant points/cameras ",
                num_constant_points, "/", num_constant_cameras, "; RMS error ",
                initial_rms_error_px, " -> ", final_rms_error_px, " px; cost ", initial_cost,
                " -> ", final_cost, "; ", message);
}

// ---------------------------------------------------------------------------
// BundleAdjuster

BundleAdjuster::BundleAdjuster(const BundleAdjustmentOptions& options,
                               const BundleAdjustmentConfig& config)
    : options_(options), config_(config) {
  ThrowIfInvalid(options_, "BundleAdjustmentOptions");
}

BundleAdjuster::~BundleAdjuster() = default;

bool BundleAdjuster::IsPointConstant(point3D_t point3D_id, const Reconstruction& reconstruction) {
  const auto cached = point_is_constant_.find(point3D_id);
  if (cached != point_is_constant_.end()) {
    return cached->second;
  }
  bool constant = false;
  if (config_.HasConstantPoint(point3D_id)) {
    constant = true;
  } else if (!config_.HasVariablePoint(point3D_id)) {
    // A point also seen by images outside the problem must stay where those
    // images see it, or the adjustment would silently break them.
    for (const TrackElement& element : reconstruction.GetPoint3D(point3D_id).track) {
      if (!config_.HasImage(element.image_id)) {
        constant = true;
        break;
      }
    }
  }
  point_is_constant_.emplace(point3D_id, constant);
  return constant;
}

bool BundleAdjuster::IsIntrinsicsConstant(const Camera& camera) const {
  return config_.HasConstantIntrinsics(camera.camera_id) ||
         FixedParamIndices(camera, options_).size() == camera.params.size();
}

void BundleAdjuster::AddObservation(Image* image, bool constant_pose, point2D_t point2D_idx,
                                    Reconstruction* reconstruction) {
  const Point2D& point2D = image->points2D[point2D_idx];
  const point3D_t point3D_id = point2D.point3D_id;
  const bool constant_point = IsPointConstant(point3D_id, *reconstruction);
  Camera& camera = reconstruction->GetCamera(image->camera_id);
  const bool constant_intrinsics = IsIntrinsicsConstant(camera);
  if (constant_pose && constant_point && constant_intrinsics) {
    return;
  }
  ValidateCamera(camera);
  Point3D& point3D = reconstruction->GetPoint3D(point3D_id);

  ceres::LossFunction* loss = constant_point || variable_point_loss_ == nullptr
                                  ? loss_function_.get()
                                  : variable_point_loss_.get();
  double inverse_sigma = 1.0;
  if (const auto& sigma = config_.GetObservationSigma()) {
    inverse_sigma = 1.0 / sigma(image->image_id, point2D_idx);
  }
  if (constant_pose) {
    problem_->AddResidualBlock(
        CreateReprojectionErrorConstantPoseCostFunction(camera.model_id, image->cam_from_world,
                                                        point2D.xy, inverse_sigma),
        loss, point3D.xyz.data(), camera.params.data());
  } else {
    problem_->AddResidualBlock(
        CreateReprojectionErrorCostFunction(camera.model_id, point2D.xy, inverse_sigma), loss,
        image->cam_from_world.rotation.coeffs().data(), image->cam_from_world.translation.data(),
        point3D.xyz.data(), camera.params.data());
    variable_poses_in_problem_.insert(image->image_id);
  }
  ++num_observations_;
  cameras_in_problem_.insert(camera.camera_id);
  (constant_point ? constant_points_in_problem_ : variable_points_in_problem_).insert(point3D_id);
}

void BundleAdjuster::ParameterizeProblem(Reconstruction* reconstruction) {
  for (const point3D_t point3D_id : constant_points_in_problem_) {
    problem_->SetParameterBlockConstant(reconstruction->GetPoint3D(point3D_id).xyz.data());
  }
  for (const image_t image_id : variable_poses_in_problem_) {
    // Eigen stores coeffs() as (x, y, z, w); ceres::QuaternionManifold would
    // read w first and perturb the wrong components.
    Image& image = reconstruction->GetImage(image_id);
    problem_->SetManifold(image.cam_from_world.rotation.coeffs().data(),
                          new ceres::EigenQuaternionManifold);
    const std::vector<int> held = config_.ConstantCamTranslationComponents(image_id);
    if (held.size() == 3) {
      problem_->SetParameterBlockConstant(image.cam_from_world.translation.data());
    } else if (!held.empty()) {
      problem_->SetManifold(image.cam_from_world.translation.data(),
                            new ceres::SubsetManifold(3, held));
    }
  }
  for (const camera_t camera_id : cameras_in_problem_) {
    Camera& camera = reconstruction->GetCamera(camera_id);
    if (IsIntrinsicsConstant(camera)) {
      problem_->SetParameterBlockConstant(camera.params.data());
      continue;
    }
    const std::vector<int> fixed = FixedParamIndices(camera, options_);
    if (!fixed.empty()) {
      problem_->SetManifold(
          camera.params.data(),
          new ceres::SubsetManifold(static_cast<int>(camera.params.size()), fixed));
    }
  }
}

void BundleAdjuster::BuildProblem(Reconstruction* reconstruction) {
  point_is_constant_.clear();
  constant_points_in_problem_.clear();
  variable_points_in_problem_.clear();
  cameras_in_problem_.clear();
  variable_poses_in_problem_.clear();
  num_observations_ = 0;
  // The previous problem refers to the previous loss function: drop it first.
  problem_.reset();
  loss_function_ = CreateLossFunction(options_);
  if (options_.variable_point_weight != 1.0) {
    variable_point_loss_ = std::make_unique<ceres::ScaledLoss>(
        loss_function_.get(), options_.variable_point_weight, ceres::DO_NOT_TAKE_OWNERSHIP);
  }
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(problem_options);
  AddImageObservations(reconstruction);
  AddOutsideObservations(reconstruction);
  ParameterizeProblem(reconstruction);
}

void BundleAdjuster::AddImageObservations(Reconstruction* reconstruction) {
  for (const image_t image_id : config_.Images()) {
    Image& image = reconstruction->GetImage(image_id);
    const bool constant_pose = config_.HasConstantCamPose(image_id);
    if (!constant_pose) {
      // The cost function assumes a unit quaternion; only variable poses may
      // be touched.
      image.cam_from_world.rotation.normalize();
    }
    for (point2D_t point2D_idx = 0; point2D_idx < image.points2D.size(); ++point2D_idx) {
      if (image.points2D[point2D_idx].HasPoint3D()) {
        AddObservation(&image, constant_pose, point2D_idx, reconstruction);
      }
    }
  }
}

void BundleAdjuster::AddOutsideObservations(Reconstruction* reconstruction) {
  for (const auto* explicit_points : {&config_.VariablePoints(), &config_.ConstantPoints()}) {
    for (const point3D_t point3D_id : *explicit_points) {
      const Point3D& point3D = reconstruction->GetPoint3D(point3D_id);
      int num_outside = 0;
      for (const TrackElement& element : point3D.track) {
        if (config_.HasImage(element.image_id)) {
          continue;
        }
        if (options_.max_outside_observations_per_point >= 0 &&
            num_outside >= options_.max_outside_observations_per_point) {
          break;
        }
        ++num_outside;
        Image& image = reconstruction->GetImage(element.image_id);
        if (element.point2D_idx >= image.points2D.size()) {
          ThrowError("BundleAdjuster: point ", point3D_id, " refers to point2D ",
                     element.point2D_idx, " of image ", element.image_id, ", which has ",
                     image.points2D.size());
        }
        AddObservation(&image, /*constant_pose=*/true, element.point2D_idx, reconstruction);
      }
    }
  }
}

BundleAdjustmentSummary BundleAdjuster::DescribeProblem(
    const Reconstruction& reconstruction) const {
  BundleAdjustmentSummary summary;
  summary.num_observations = num_observations_;
  summary.num_residuals = static_cast<size_t>(problem_->NumResiduals());
  summary.num_parameter_blocks = static_cast<size_t>(problem_->NumParameterBlocks());
  std::vector<double*> blocks;
  problem_->GetParameterBlocks(&blocks);
  for (double* block : blocks) {
    if (problem_->IsParameterBlockConstant(block)) {
      ++summary.num_constant_parameter_blocks;
    }
  }
  summary.num_variable_poses = variable_poses_in_problem_.size();
  summary.num_variable_points = variable_points_in_problem_.size();
  summary.num_constant_points = constant_points_in_problem_.size();
  for (const camera_t camera_id : cameras_in_problem_) {
    if (IsIntrinsicsConstant(reconstruction.GetCamera(camera_id))) {
      ++summary.num_constant_cameras;
    } else {
      ++summary.num_variable_cameras;
    }
  }
  return summary;
}

BundleAdjustmentSummary BundleAdjuster::Solve(Reconstruction* reconstruction) {
  CHECK(reconstruction != nullptr);
  BuildProblem(reconstruction);
  BundleAdjustmentSummary summary = DescribeProblem(*reconstruction);
  if (summary.num_residuals == 0) {
    summary.message = "no observation with a variable parameter";
    return summary;
  }
  ceres::Solver::Options solver_options =
      MakeSolverOptions(options_, summary.num_variable_poses, problem_->NumResiduals());
  summary.initial_rms_error_px = RmsReprojectionError(problem_.get());
  ceres::Solver::Summary ceres_summary;
  std::unique_ptr<PoseChangeCallback> pose_change;
  if (options_.pose_change_tolerance > 0.0 && !variable_poses_in_problem_.empty()) {
    std::vector<const Rigid3d*> poses;
    std::vector<double> scales;
    for (const image_t image_id : variable_poses_in_problem_) {
      poses.push_back(&reconstruction->GetImage(image_id).cam_from_world);
      scales.push_back(MedianPointDepth(*reconstruction, image_id));
    }
    pose_change = std::make_unique<PoseChangeCallback>(std::move(poses), std::move(scales),
                                                       options_.pose_change_tolerance);
    solver_options.callbacks.push_back(pose_change.get());
    solver_options.update_state_every_iteration = true;
  }
  ceres::Solve(solver_options, problem_.get(), &ceres_summary);
  summary.final_rms_error_px = RmsReprojectionError(problem_.get());
  for (const image_t image_id : variable_poses_in_problem_) {
    reconstruction->GetImage(image_id).cam_from_world.rotation.normalize();
  }
  CopyCeresSummary(ceres_summary, &summary);
  if (options_.print_summary) {
    LOG(INFO) << summary.BriefReport();
  }
  return summary;
}

BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentOptions& options,
                                     const BundleAdjustmentConfig& config,
                                     Reconstruction* reconstruction) {
  BundleAdjuster adjuster(options, config);
  return adjuster.Solve(reconstruction);
}

}  // namespace anchorloc
