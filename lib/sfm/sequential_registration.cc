#include "sfm/sequential_registration.h"

#include <algorithm>
#include <fstream>
#include <iomanip>

#include <glog/logging.h>

#include "sfm/registration_common.h"
#include "sfm/sequential_registrar.h"
#include "util/error.h"

namespace anchorloc {

bool SequentialRegistrationOptions::Check() const {
  return num_spatial_neighbors >= 0 && spatial_max_angle_deg > 0 &&
         spatial_max_angle_deg <= 180 && spatial_num_searched >= 0 &&
         num_retrieval_candidates >= 0 && num_temporal_neighbors >= 0 &&
         max_temporal_gap >= 1 && max_velocity_gap >= 1 &&
         max_correspondences_per_keypoint >= 1 && matching.Check() && pose.Check() &&
         motion.Check() && prior_gate_radius_px > 0 && triangulation.Check() &&
         max_num_computed_triangulation_pairs >= 0 && local_ba_interval >= 1 &&
         local_ba_window >= 1 && local_ba_max_iterations >= 1 && final_ba_max_iterations >= 1 &&
         bundle.Check() && retry_delay >= 1 && max_consecutive_failures >= 1 &&
         relocalization_min_num_inliers >= 3 && feature_cache_size >= 1;
}

const char* RegistrationMethodName(RegistrationMethod method) {
  switch (method) {
    case RegistrationMethod::kNone: return "none";
    case RegistrationMethod::kAnchor: return "anchor";
    case RegistrationMethod::kForward: return "forward";
    case RegistrationMethod::kBackward: return "backward";
    case RegistrationMethod::kRetry: return "retry";
    case RegistrationMethod::kRelocalized: return "relocalised";
  }
  return "unknown";
}

void WriteRegistrationLog(const std::vector<FrameRecord>& frames,
                          const std::filesystem::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  stream << "name,registered,how,spatial_candidates,retrieval_candidates,temporal_candidates,"
            "matches_2d3d,inliers,mean_reproj_error_px,ms,prior_gated,anchor_jump,anchor_jump_deg\n";
  stream << std::setprecision(6);
  for (const FrameRecord& frame : frames) {
    stream << frame.name << ',' << (frame.registered ? 1 : 0) << ','
           << RegistrationMethodName(frame.method) << ',' << frame.num_spatial << ','
           << frame.num_retrieval << ',' << frame.num_temporal << ','
           << frame.num_correspondences << ',' << frame.num_inliers << ','
           << frame.mean_reproj_error_px << ',' << frame.time_ms << ','
           << (frame.prior_gated ? 1 : 0) << ',';
    if (frame.anchor_jump) stream << *frame.anchor_jump;
    stream << ',';
    if (frame.anchor_jump_deg) stream << *frame.anchor_jump_deg;
    stream << '\n';
  }
  stream.close();
  if (!stream) ThrowError(path.string(), ": write failed");
}

SequentialRegistrationSummary RegisterSequence(
    const Database& database, const std::vector<std::string>& frame_names,
    const SequentialRegistrationOptions& options, Reconstruction* model,
    const std::map<image_t, std::vector<image_t>>& retrieval,
    const std::function<void(const RegistrationProgress&)>& progress) {
  internal::SequentialRegistrar registrar(database, frame_names, options, model, retrieval,
                                          progress);
  return registrar.Run();
}

namespace internal {

SequentialRegistrar::SequentialRegistrar(
    const Database& database, const std::vector<std::string>& frame_names,
    const SequentialRegistrationOptions& options, Reconstruction* model,
    const std::map<image_t, std::vector<image_t>>& retrieval,
    const std::function<void(const RegistrationProgress&)>& progress)
    : database_(database),
      options_(options),
      model_(model),
      retrieval_(retrieval),
      progress_(progress),
      features_(&database, static_cast<size_t>(std::max(1, options.feature_cache_size))) {
  if (!options_.Check()) ThrowError("invalid SequentialRegistration options");
  CheckModelMatchesDatabase(*model_, database_, "input model");
  const std::unordered_map<std::string, DatabaseImage> by_name = DatabaseImagesByName(database_);
  for (const std::string& name : frame_names) {
    const auto it = by_name.find(name);
    if (it == by_name.end()) {
      ThrowError("frame '", name, "' is not an image of ", database_.path().string());
    }
    if (!frame_of_image_.emplace(it->second.image_id, frames_.size()).second) {
      ThrowError("frame '", name, "' is listed twice");
    }
    Frame frame;
    frame.image = it->second;
    frame.anchor = model_->ExistsImage(frame.image.image_id);
    frame.registered = frame.anchor;
    frame.record.name = name;
    frame.record.image_id = frame.image.image_id;
    if (frame.anchor) {
      frame.record.registered = true;
      frame.record.method = RegistrationMethod::kAnchor;
      frame.scene_depth = MedianPointDepth(*model_, frame.image.image_id);
    }
    frames_.push_back(std::move(frame));
  }
  std::vector<image_t> reference;
  for (const image_t image_id : model_->ImageIds()) {
    if (frame_of_image_.count(image_id) == 0) reference.push_back(image_id);
  }
  reference_ids_.insert(reference.begin(), reference.end());
  reference_list_ = reference;
  reference_index_ = std::make_unique<ReferenceCameraIndex>(*model_, reference);
  max_input_point3D_id_ = MaxPoint3DId(*model_);
  pairs_ = VerifiedPairIndex(database_.ReadVerifiedImagePairs());
  matcher_ = std::make_unique<CandidateMatcher>(&database_, &features_, &pairs_,
                                                options_.matching);
  LOG(INFO) << frames_.size() << " frames, " << reference.size() << " reference images, "
            << model_->NumPoints3D() << " points, " << pairs_.NumPairs()
            << " verified pairs in the database";
}

SequentialRegistrationSummary SequentialRegistrar::Run() {
  timer_.Restart();
  size_t earliest = frames_.size();
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (!frames_[i].anchor) continue;
    earliest = std::min(earliest, i);
    registration_order_.push_back(i);
    ++num_registered_;
  }
  if (earliest == frames_.size()) {
    ThrowError("no frame of the list is registered in the input model: register anchors first "
               "(anchor_register)");
  }
  num_done_ = 1;  // the earliest anchor; later ones count when the pass reaches them
  LOG(INFO) << registration_order_.size() << " anchors; the earliest is frame " << earliest
            << " (" << frames_[earliest].record.name << ")";
  direction_ = 1;
  RunPass(+1);
  if (options_.backward_pass) {
    direction_ = -1;
    RunPass(-1);
  }
  if (options_.retry_failed) RetryPending(0, /*all=*/true);
  summary_.registration_time_s = timer_.ElapsedSeconds();
  if (options_.final_ba) FinalBundleAdjustment();
  for (const Frame& frame : frames_) summary_.frames.push_back(frame.record);
  summary_.num_registered = num_registered_;
  for (const point3D_t id : model_->Point3DIds()) {
    summary_.num_new_points += id > max_input_point3D_id_ ? 1 : 0;
  }
  return std::move(summary_);
}

void SequentialRegistrar::RunPass(int direction) {
  size_t earliest = 0;
  while (!frames_[earliest].anchor) ++earliest;
  int consecutive_failures = 0;
  const RegistrationMethod method =
      direction > 0 ? RegistrationMethod::kForward : RegistrationMethod::kBackward;
  for (long i = static_cast<long>(earliest) + direction;
       i >= 0 && i < static_cast<long>(frames_.size()); i += direction) {
    const size_t index = static_cast<size_t>(i);
    if (frames_[index].anchor) {
      CheckAnchor(index);
      consecutive_failures = 0;
      continue;
    }
    if (frames_[index].registered) continue;
    bool registered = RegisterFrame(index, Mode::kTrack, method);
    if (!registered) {
      ++consecutive_failures;
      if (options_.relocalize && consecutive_failures >= options_.max_consecutive_failures) {
        registered = RegisterFrame(index, Mode::kRelocalize, RegistrationMethod::kRelocalized);
      }
    }
    ++num_done_;
    if (registered) {
      consecutive_failures = 0;
      if (options_.retry_failed) RetryPending(index, /*all=*/false);
    } else if (options_.retry_failed) {
      pending_retries_.push_back(index);
    }
    ReportProgress();
  }
}

bool SequentialRegistrar::RegisterFrame(size_t index, Mode mode, RegistrationMethod method) {
  Timer timer;
  Attempt attempt = EstimatePose(index, mode);
  FrameRecord& record = frames_[index].record;
  if (attempt.success) {
    Commit(index, &attempt);
    record.registered = true;
    record.method = method;
  }
  record.time_ms = timer.ElapsedMilliseconds();
  VLOG(1) << record.name << ": " << (attempt.success ? RegistrationMethodName(method) : "failed")
          << ", " << record.num_inliers << "/" << record.num_correspondences << " inliers";
  return attempt.success;
}

void SequentialRegistrar::CheckAnchor(size_t index) {
  Timer timer;
  Attempt attempt = EstimatePose(index, Mode::kAnchorCheck);
  FrameRecord& record = frames_[index].record;
  record.registered = true;
  record.method = RegistrationMethod::kAnchor;
  const Rigid3d& anchor_pose = Pose(index);
  if (attempt.success) {
    record.anchor_jump = CenterDistance(attempt.estimate.cam_from_world, anchor_pose);
    record.anchor_jump_deg = RotationDifferenceDeg(attempt.estimate.cam_from_world, anchor_pose);
    LOG(INFO) << "anchor " << record.name << " reached by tracking: the tracked pose is "
              << *record.anchor_jump << " (model units) and " << *record.anchor_jump_deg
              << " deg from the anchor's; tracking continues from the anchor";
  } else {
    LOG(INFO) << "anchor " << record.name << " reached, but tracking found no pose for it";
  }
  // The anchor's pose stays; its matches still link and triangulate points.
  if (options_.triangulate) Triangulate(index, &attempt);
  registration_order_.push_back(index);
  record.time_ms = timer.ElapsedMilliseconds();
  ++num_done_;
  ReportProgress();
}

void SequentialRegistrar::RetryPending(size_t current, bool all) {
  std::vector<size_t> keep;
  for (const size_t index : pending_retries_) {
    const long distance = std::labs(static_cast<long>(current) - static_cast<long>(index));
    if (frames_[index].registered || frames_[index].retried) continue;
    if (!all && distance < options_.retry_delay) {
      keep.push_back(index);
      continue;
    }
    frames_[index].retried = true;
    if (RegisterFrame(index, Mode::kRetry, RegistrationMethod::kRetry)) continue;
    // Still failing: relocalisation by retrieval alone is the last resort.
    if (options_.relocalize) {
      RegisterFrame(index, Mode::kRelocalize, RegistrationMethod::kRelocalized);
    }
  }
  pending_retries_ = std::move(keep);
}

void SequentialRegistrar::Commit(size_t index, Attempt* attempt) {
  Frame& frame = frames_[index];
  const std::shared_ptr<const KeypointPositionList> keypoints =
      features_.Keypoints(frame.image.image_id);
  AddRegisteredImage(frame.image, *keypoints, attempt->estimate.cam_from_world, model_);
  LinkPoseInliers(model_, frame.image.image_id, attempt->correspondences,
                  attempt->estimate.inlier_mask);
  frame.registered = true;
  ++num_registered_;
  if (options_.triangulate) Triangulate(index, attempt);
  if (options_.record_computed_matches) RecordComputedMatches(index, attempt->matches);
  frame.scene_depth = MedianPointDepth(*model_, frame.image.image_id);
  registration_order_.push_back(index);
  if (++num_since_local_ba_ >= options_.local_ba_interval) LocalBundleAdjustment();
}

void SequentialRegistrar::LocalBundleAdjustment() {
  num_since_local_ba_ = 0;
  std::vector<image_t> window;
  std::unordered_set<size_t> seen;
  for (auto it = registration_order_.rbegin();
       it != registration_order_.rend() && window.size() < static_cast<size_t>(options_.local_ba_window);
       ++it) {
    if (seen.insert(*it).second) window.push_back(frames_[*it].image.image_id);
  }
  RegistrationBundleOptions bundle = options_.bundle;
  bundle.solver.max_num_iterations = options_.local_ba_max_iterations;
  const point3D_t max_input = max_input_point3D_id_;
  const RegistrationBundleSummary result = AdjustRegisteredFrames(
      model_, window, [max_input](point3D_t id) { return id <= max_input; }, bundle);
  ++summary_.num_local_bundle_adjustments;
  VLOG(1) << "windowed BA over " << window.size() << " frames: " << result.solve.BriefReport();
}

void SequentialRegistrar::FinalBundleAdjustment() {
  Timer timer;
  std::vector<image_t> registered;
  for (const Frame& frame : frames_) {
    if (frame.registered) registered.push_back(frame.image.image_id);
  }
  RegistrationBundleOptions bundle = options_.bundle;
  bundle.solver.max_num_iterations = options_.final_ba_max_iterations;
  const point3D_t max_input = max_input_point3D_id_;
  std::vector<camera_t> variable_cameras;
  if (options_.refine_intrinsics) {
    std::unordered_set<camera_t> reference_cameras;
    for (const image_t image_id : reference_list_) {
      reference_cameras.insert(model_->GetImage(image_id).camera_id);
    }
    std::unordered_set<camera_t> seen;
    for (const image_t image_id : registered) {
      const camera_t camera_id = model_->GetImage(image_id).camera_id;
      if (reference_cameras.count(camera_id) == 0 && seen.insert(camera_id).second) {
        variable_cameras.push_back(camera_id);
      }
    }
  }
  summary_.final_bundle = AdjustRegisteredFrames(
      model_, registered, [max_input](point3D_t id) { return id <= max_input; }, bundle,
      variable_cameras);
  summary_.final_ba_time_s = timer.ElapsedSeconds();
  LOG(INFO) << "final bundle adjustment over " << registered.size()
            << " frames: " << summary_.final_bundle.solve.BriefReport() << "; "
            << summary_.final_bundle.num_filtered_observations << " observations filtered";
}

void SequentialRegistrar::ReportProgress() {
  if (!progress_) return;
  RegistrationProgress progress;
  progress.num_done = std::min(num_done_, frames_.size());
  progress.num_frames = frames_.size();
  progress.num_registered = num_registered_;
  progress.elapsed_s = timer_.ElapsedSeconds();
  progress_(progress);
}

}  // namespace internal
}  // namespace anchorloc
