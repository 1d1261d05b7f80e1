#include "sfm/sequential_registration.h"

#include "sfm/registrar.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool SequentialRegistrationOptions::Check() const {
  CHECK_OPTION_GE(num_spatial_neighbors, 0);
  CHECK_OPTION_GE(bridge_min_frames, 3);
  CHECK_OPTION_GE(bridge_window_frames, bridge_min_frames);
  CHECK_OPTION_GE(bridge_max_side_gap, 1.0);
  CHECK_OPTION_GE(bridge_max_matches_per_pair, 8);
  CHECK_OPTION_GE(bridge_min_end_inliers, 0);
  CHECK_OPTION_GE(turn_max_speed_depth_ratio, 0.0);
  CHECK_OPTION_GE(turn_min_frames, 1);
  CHECK_OPTION_GE(turn_min_correspondences, 0);
  CHECK_OPTION_GT(turn_max_mean_error_px, 0.0);
  CHECK_OPTION_NESTED(turn_rotation);
  CHECK_OPTION_GE(turn_check_min_num_points, 1);
  CHECK_OPTION_GE(turn_check_min_inlier_share, 0.0);
  CHECK_OPTION_LE(turn_check_min_inlier_share, 1.0);
  CHECK_OPTION_GE(retry_max_near_steps, 1);
  CHECK_OPTION_GE(sandwich_max_span, 2);
  CHECK_OPTION_GE(sandwich_min_num_inliers, 6);
  CHECK_OPTION_GE(sandwich_max_translation_change_depth_ratio, 0.0);
  CHECK_OPTION_GE(sandwich_max_rotation_change_deg, 0.0);
  CHECK_OPTION_GE(weak_frame_max_inliers, 0);
  CHECK_OPTION_NESTED(bridge_piece);
  CHECK_OPTION_NESTED(bridge_placement);
  CHECK_OPTION(weight_by_point_uncertainty || !held_pose_uses_video_points,
               held_pose_uses_video_points, "be off unless weight_by_point_uncertainty is on");
  CHECK_OPTION_GT(spatial_max_angle_deg, 0);
  CHECK_OPTION_LE(spatial_max_angle_deg, 180);
  CHECK_OPTION_GE(spatial_num_searched, 0);
  CHECK_OPTION_GE(num_retrieval_candidates, 0);
  CHECK_OPTION_GE(num_temporal_neighbors, 0);
  CHECK_OPTION_GE(max_temporal_gap, 1);
  CHECK_OPTION_GE(max_velocity_gap, 1);
  CHECK_OPTION_GE(max_correspondences_per_keypoint, 1);
  CHECK_OPTION_NESTED(matching);
  CHECK_OPTION_NESTED(pose);
  CHECK_OPTION_NESTED(motion);
  CHECK_OPTION_NESTED(relocalization_bound);
  CHECK_OPTION_GT(prior_gate_radius_px, 0);
  CHECK_OPTION_GE(min_gated_inlier_share, 0);
  CHECK_OPTION_LE(min_gated_inlier_share, 1);
  CHECK_OPTION_GE(min_num_reference_inliers, 0);
  CHECK_OPTION_GE(drift_max_reference_share, 0.0);
  CHECK_OPTION_LE(drift_max_reference_share, 1.0);
  CHECK_OPTION_NESTED(triangulation);
  CHECK_OPTION_GE(max_num_computed_triangulation_pairs, 0);
  CHECK_OPTION_GE(local_ba_interval, 1);
  CHECK_OPTION_GE(local_ba_window, 1);
  CHECK_OPTION_GE(local_ba_max_iterations, 1);
  CHECK_OPTION_GE(final_ba_max_iterations, 1);
  CHECK_OPTION_NESTED(bundle);
  CHECK_OPTION_GE(retry_delay, 1);
  CHECK_OPTION_GE(max_consecutive_failures, 1);
  CHECK_OPTION_GE(relocalization_min_num_inliers, 3);
  CHECK_OPTION_GE(revision_min_support_ratio, 0.0);
  CHECK_OPTION_GE(feature_cache_size, 1);
  CHECK_OPTION_GE(checkpoint_interval, 0);
  CHECK_OPTION_GT(anchor_yield_rotation_deg, 0);
  CHECK_OPTION_GT(anchor_yield_distance_depth_ratio, 0);
  return true;
}

SequentialRegistrationSummary RegisterSequence(
    const Database& database, const std::vector<std::string>& frame_names,
    const SequentialRegistrationOptions& options, Reconstruction* model,
    const std::map<image_t, std::vector<image_t>>& retrieval,
    const SequentialRegistrationHooks& hooks) {
  internal::SequentialRegistrar registrar(database, frame_names, options, model, retrieval, hooks);
  return registrar.Run();
}

LiveSequenceRegistration::LiveSequenceRegistration(
    const Database& database, const std::vector<std::string>& frame_names,
    const SequentialRegistrationOptions& options, Reconstruction* model,
    std::map<image_t, std::vector<image_t>> retrieval)
    : retrieval_(std::move(retrieval)),
      registrar_(std::make_unique<internal::SequentialRegistrar>(
          database, frame_names, options, model, retrieval_, SequentialRegistrationHooks())),
      database_(&database) {}

LiveSequenceRegistration::~LiveSequenceRegistration() = default;

void LiveSequenceRegistration::Start() { registrar_->StartLive(); }

void LiveSequenceRegistration::Add(const std::string& frame_name,
                                   const std::vector<image_t>& retrieval) {
  const std::optional<DatabaseImage> image = database_->ReadImageWithName(frame_name);
  if (!image) {
    ThrowError("frame '", frame_name, "' is not an image of ", database_->path().string());
  }
  if (!retrieval.empty()) retrieval_[image->image_id] = retrieval;
  registrar_->AppendLive(*image);
}

std::vector<size_t> LiveSequenceRegistration::TakeNewlyRegistered() {
  reported_.resize(registrar_->NumFrames(), 0);
  std::vector<size_t> newly;
  for (size_t i = 0; i < reported_.size(); ++i) {
    if (!reported_[i] && registrar_->IsRegistered(i)) {
      reported_[i] = 1;
      newly.push_back(i);
    }
  }
  return newly;
}

const Rigid3d& LiveSequenceRegistration::CamFromWorld(size_t index) const {
  return registrar_->Pose(index);
}

SequentialRegistrationSummary LiveSequenceRegistration::Finish() {
  return registrar_->FinishLive();
}

}  // namespace anchorloc
