#include "sfm/sequential_registration.h"

#include <algorithm>
#include <fstream>
#include <iomanip>

#include <glog/logging.h>

#include "sfm/registration_checkpoint.h"
#include "sfm/registration_common.h"
#include "sfm/sequential_registrar.h"
#include "util/error.h"

namespace anchorloc {

bool SequentialRegistrationOptions::Check() const {
  return num_spatial_neighbors >= 0 && spatial_max_angle_deg > 0 && spatial_max_angle_deg <= 180 &&
         spatial_num_searched >= 0 && num_retrieval_candidates >= 0 &&
         num_temporal_neighbors >= 0 && max_temporal_gap >= 1 && max_velocity_gap >= 1 &&
         max_correspondences_per_keypoint >= 1 && matching.Check() && pose.Check() &&
         motion.Check() && prior_gate_radius_px > 0 && min_gated_inlier_share >= 0 &&
         min_gated_inlier_share <= 1 && min_num_reference_inliers >= 0 && triangulation.Check() &&
         max_num_computed_triangulation_pairs >= 0 && local_ba_interval >= 1 &&
         local_ba_window >= 1 && local_ba_max_iterations >= 1 && final_ba_max_iterations >= 1 &&
         bundle.Check() && retry_delay >= 1 && max_consecutive_failures >= 1 &&
         relocalization_min_num_inliers >= 3 && feature_cache_size >= 1 &&
         checkpoint_interval >= 0 && anchor_yield_rotation_deg > 0 &&
         anchor_yield_distance_depth_ratio > 0;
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

const char* AnchorCheckName(AnchorCheck check) {
  switch (check) {
    case AnchorCheck::kNotChecked: return "";
    case AnchorCheck::kNoTrackedPose: return "no_tracked_pose";
    case AnchorCheck::kAgreed: return "agreed";
    case AnchorCheck::kKept: return "kept";
    case AnchorCheck::kYielded: return "yielded";
    case AnchorCheck::kDropped: return "dropped";
  }
  return "unknown";
}

void WriteRegistrationLog(const std::vector<FrameRecord>& frames,
                          const std::filesystem::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  stream << "name,registered,how,spatial_candidates,retrieval_candidates,temporal_candidates,"
            "matches_2d3d,inliers,mean_reproj_error_px,ms,prior_gated,anchor_jump,anchor_jump_deg,"
            "anchor_check\n";
  stream << std::setprecision(6);
  for (const FrameRecord& frame : frames) {
    stream << frame.name << ',' << (frame.registered ? 1 : 0) << ','
           << RegistrationMethodName(frame.method) << ',' << frame.num_spatial << ','
           << frame.num_retrieval << ',' << frame.num_temporal << ',' << frame.num_correspondences
           << ',' << frame.num_inliers << ',' << frame.mean_reproj_error_px << ',' << frame.time_ms
           << ',' << (frame.prior_gated ? 1 : 0) << ',';
    if (frame.anchor_jump) stream << *frame.anchor_jump;
    stream << ',';
    if (frame.anchor_jump_deg) stream << *frame.anchor_jump_deg;
    stream << ',' << AnchorCheckName(frame.anchor_check) << '\n';
  }
  stream.close();
  if (!stream) ThrowError(path.string(), ": write failed");
}

SequentialRegistrationSummary RegisterSequence(
    const Database& database, const std::vector<std::string>& frame_names,
    const SequentialRegistrationOptions& options, Reconstruction* model,
    const std::map<image_t, std::vector<image_t>>& retrieval,
    const SequentialRegistrationHooks& hooks) {
  internal::SequentialRegistrar registrar(database, frame_names, options, model, retrieval, hooks);
  return registrar.Run();
}

namespace internal {

SequentialRegistrar::SequentialRegistrar(const Database& database,
                                         const std::vector<std::string>& frame_names,
                                         const SequentialRegistrationOptions& options,
                                         Reconstruction* model,
                                         const std::map<image_t, std::vector<image_t>>& retrieval,
                                         const SequentialRegistrationHooks& hooks)
    : database_(database),
      options_(options),
      model_(model),
      retrieval_(retrieval),
      hooks_(hooks),
      features_(&database, static_cast<size_t>(std::max(1, options.feature_cache_size))) {
  if (!options_.Check()) ThrowError("invalid SequentialRegistration options");
  ConformModelToDatabase(database_, "input model", model_);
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
  {
    // The reference passes were filmed like the query: their median step (in
    // name order) is the scale of one step's motion.
    std::vector<std::pair<std::string, Rigid3d>> named;
    for (const image_t image_id : reference) {
      const Image& image = model_->GetImage(image_id);
      named.emplace_back(image.name, image.cam_from_world);
    }
    std::sort(named.begin(), named.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<Rigid3d> poses;
    for (const auto& [name, pose] : named) poses.push_back(pose);
    reference_step_ = MedianStep(poses);
  }
  max_input_point3D_id_ = MaxPoint3DId(*model_);
  pairs_ = VerifiedPairIndex(database_.ReadVerifiedImagePairs());
  matcher_ = std::make_unique<CandidateMatcher>(&database_, &features_, &pairs_, options_.matching);
  LOG(INFO) << frames_.size() << " frames, " << reference.size() << " reference images, "
            << model_->NumPoints3D() << " points, " << pairs_.NumPairs()
            << " verified pairs in the database; the reference's median step is "
            << reference_step_.distance << " (model units) and " << reference_step_.rotation_deg
            << " deg";
}

SequentialRegistrationSummary SequentialRegistrar::Run() {
  timer_.Restart();
  using Stage = RegistrationState::Stage;
  if (hooks_.resume != nullptr) {
    ResumeFrom(*hooks_.resume);
  } else {
    StartFromAnchors();
  }
  if (stage_ == Stage::kForward) {
    direction_ = 1;
    RunPass(+1);
    stage_ = Stage::kBackward;
    next_index_ = static_cast<long>(earliest_anchor_) - 1;
    consecutive_failures_ = 0;
  }
  if (stage_ == Stage::kBackward) {
    direction_ = -1;
    if (options_.backward_pass) RunPass(-1);
    stage_ = Stage::kRetries;
  }
  if (stage_ == Stage::kRetries) {
    if (options_.retry_failed) RetryPending(0, /*all=*/true);
    stage_ = Stage::kDone;
  }
  summary_.registration_time_s = elapsed_before_s_ + timer_.ElapsedSeconds();
  if (options_.final_ba) FinalBundleAdjustment();
  for (const Frame& frame : frames_) summary_.frames.push_back(frame.record);
  summary_.num_registered = num_registered_;
  for (const point3D_t id : model_->Point3DIds()) {
    summary_.num_new_points += id > max_input_point3D_id_ ? 1 : 0;
  }
  return std::move(summary_);
}

void SequentialRegistrar::StartFromAnchors() {
  // The reference's largest point id. Points get ids above every existing
  // one, so those anchor_register added lie above the reference's; each has
  // an anchor in its track. The largest id of a point no frame observes is
  // thus at most the reference's largest, and above it only points an anchor
  // placed. (A resumed run reads it from its checkpoint: by then frames
  // observe reference points.)
  for (const point3D_t point3D_id : model_->Point3DIds()) {
    bool seen_by_frame = false;
    for (const TrackElement& element : model_->GetPoint3D(point3D_id).track) {
      if (frame_of_image_.count(element.image_id) > 0) {
        seen_by_frame = true;
        break;
      }
    }
    if (!seen_by_frame) max_reference_point3D_id_ = std::max(max_reference_point3D_id_, point3D_id);
  }
  earliest_anchor_ = frames_.size();
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (!frames_[i].anchor) continue;
    earliest_anchor_ = std::min(earliest_anchor_, i);
    frames_[i].track_root = static_cast<long>(i);
    registration_order_.push_back(i);
    ++num_registered_;
  }
  if (earliest_anchor_ == frames_.size()) {
    ThrowError(
        "no frame of the list is registered in the input model: register anchors first "
        "(anchor_register)");
  }
  num_done_ = 1;  // the earliest anchor; later ones count when the pass reaches them
  stage_ = RegistrationState::Stage::kForward;
  next_index_ = static_cast<long>(earliest_anchor_) + 1;
  LOG(INFO) << registration_order_.size() << " anchors; the earliest is frame " << earliest_anchor_
            << " (" << frames_[earliest_anchor_].record.name << ")";
}

void SequentialRegistrar::ResumeFrom(const RegistrationState& state) {
  if (state.frames.size() != frames_.size()) {
    ThrowError("the checkpoint holds ", state.frames.size(), " frames, the frame list ",
               frames_.size(), "; resume with the same frames");
  }
  earliest_anchor_ = frames_.size();
  for (size_t i = 0; i < frames_.size(); ++i) {
    const RegistrationState::Frame& saved = state.frames[i];
    if (saved.record.name != frames_[i].record.name) {
      ThrowError("frame ", i, " is '", frames_[i].record.name, "' but the checkpoint has '",
                 saved.record.name, "'; resume with the same frames");
    }
    Frame& frame = frames_[i];
    frame.anchor = saved.anchor;
    frame.registered = saved.registered;
    frame.retried = saved.retried;
    frame.scene_depth = saved.scene_depth;
    frame.track_root = saved.track_root;
    frame.confirmed = saved.confirmed;
    frame.record = saved.record;
    if (frame.registered != model_->ExistsImage(frame.image.image_id)) {
      ThrowError("checkpoint: frame '", frame.record.name, "' is ",
                 frame.registered ? "registered" : "not registered",
                 " in the state but not so in the model");
    }
    // A dropped anchor still marks where the forward pass began.
    if (frame.anchor || frame.record.anchor_check == AnchorCheck::kDropped) {
      earliest_anchor_ = std::min(earliest_anchor_, i);
    }
  }
  if (earliest_anchor_ == frames_.size()) ThrowError("checkpoint: no anchor among the frames");
  max_input_point3D_id_ = state.max_input_point3D_id;
  max_reference_point3D_id_ = state.max_reference_point3D_id;
  registration_order_ = state.registration_order;
  pending_retries_ = state.pending_retries;
  num_since_local_ba_ = state.num_since_local_ba;
  num_done_ = state.num_done;
  num_registered_ = state.num_registered;
  summary_.num_local_bundle_adjustments = state.num_local_bundle_adjustments;
  elapsed_before_s_ = state.elapsed_s;
  stage_ = state.stage;
  next_index_ = state.next_index;
  consecutive_failures_ = state.consecutive_failures;
  LOG(INFO) << "resuming at stage " << static_cast<int>(stage_) << ", frame " << next_index_ << ": "
            << num_registered_ << " of " << frames_.size() << " frames registered";
}

void SequentialRegistrar::MaybeCheckpoint() {
  if (options_.checkpoint_interval <= 0 || !hooks_.checkpoint) return;
  if (++num_since_checkpoint_ < options_.checkpoint_interval) return;
  num_since_checkpoint_ = 0;
  RegistrationState state;
  state.stage = stage_;
  state.next_index = next_index_;
  state.consecutive_failures = consecutive_failures_;
  state.max_input_point3D_id = max_input_point3D_id_;
  state.max_reference_point3D_id = max_reference_point3D_id_;
  for (const Frame& frame : frames_) {
    state.frames.push_back({frame.anchor, frame.registered, frame.retried, frame.scene_depth,
                            frame.track_root, frame.confirmed, frame.record});
  }
  state.registration_order = registration_order_;
  state.pending_retries = pending_retries_;
  state.num_since_local_ba = num_since_local_ba_;
  state.num_done = num_done_;
  state.num_registered = num_registered_;
  state.num_local_bundle_adjustments = summary_.num_local_bundle_adjustments;
  state.elapsed_s = elapsed_before_s_ + timer_.ElapsedSeconds();
  hooks_.checkpoint(*model_, state);
}

void SequentialRegistrar::RunPass(int direction) {
  const RegistrationMethod method =
      direction > 0 ? RegistrationMethod::kForward : RegistrationMethod::kBackward;
  for (; next_index_ >= 0 && next_index_ < static_cast<long>(frames_.size());) {
    const size_t index = static_cast<size_t>(next_index_);
    next_index_ += direction;
    if (frames_[index].anchor) {
      CheckAnchor(index);
      consecutive_failures_ = 0;
      MaybeCheckpoint();
      continue;
    }
    if (frames_[index].registered) continue;
    bool registered = RegisterFrame(index, Mode::kTrack, method);
    if (!registered) {
      ++consecutive_failures_;
      if (options_.relocalize && consecutive_failures_ >= options_.max_consecutive_failures) {
        registered = RegisterFrame(index, Mode::kRelocalize, RegistrationMethod::kRelocalized);
      }
    }
    ++num_done_;
    if (registered) {
      consecutive_failures_ = 0;
      if (options_.retry_failed) RetryPending(index, /*all=*/false);
    } else if (options_.retry_failed) {
      pending_retries_.push_back(index);
    }
    ReportProgress();
    MaybeCheckpoint();
  }
}

bool SequentialRegistrar::RegisterFrame(size_t index, Mode mode, RegistrationMethod method) {
  Timer timer;
  Attempt attempt = EstimatePose(index, mode);
  FrameRecord& record = frames_[index].record;
  if (attempt.success) {
    const long root = mode == Mode::kRelocalize ? static_cast<long>(index) : PriorRoot(index, mode);
    Commit(index, &attempt);
    frames_[index].track_root = root;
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
  Frame& frame = frames_[index];
  FrameRecord& record = frame.record;
  record.registered = true;
  record.method = RegistrationMethod::kAnchor;
  frame.track_root = static_cast<long>(index);
  bool triangulate = options_.triangulate;
  if (attempt.success) {
    const long root = PriorRoot(index, Mode::kAnchorCheck);
    const Rigid3d& anchor_pose = Pose(index);
    record.anchor_jump = CenterDistance(attempt.estimate.cam_from_world, anchor_pose);
    record.anchor_jump_deg = RotationDifferenceDeg(attempt.estimate.cam_from_world, anchor_pose);
    const std::string jump =
        StrCat("anchor ", record.name, " reached by tracking from frame ", root,
               ": the tracked pose is ", *record.anchor_jump, " (model units) and ",
               *record.anchor_jump_deg, " deg from the anchor's");
    if (!AnchorFarFromTracking(record)) {
      record.anchor_check = AnchorCheck::kAgreed;
      frame.confirmed = true;
      frames_[root].confirmed = true;
      LOG(INFO) << jump << "; tracking continues from the anchor";
    } else if (!options_.anchors_yield_to_tracking) {
      record.anchor_check = AnchorCheck::kKept;
      LOG(WARNING) << jump << ", beyond the bounds; tracking continues from the anchor";
    } else if (frames_[root].confirmed) {
      record.anchor_check = AnchorCheck::kYielded;
      LOG(WARNING) << jump
                   << ", beyond the bounds, and an anchor confirmed that tracking; "
                      "the anchor is taken for a repeated part and tracking's pose replaces it";
      YieldAnchorToTracking(index, &attempt);
      frame.track_root = root;
      record.method = direction_ > 0 ? RegistrationMethod::kForward : RegistrationMethod::kBackward;
    } else {
      record.anchor_check = AnchorCheck::kKept;
      LOG(WARNING) << jump
                   << ", beyond the bounds, and no anchor confirmed that tracking; "
                      "the anchor is kept and the frames tracked from frame "
                   << root << " are registered again from it";
      RetrackFrom(index, root);
      triangulate = false;  // the attempt's partners are gone; the new ones used it
    }
  } else {
    record.anchor_check = AnchorCheck::kNoTrackedPose;
    LOG(INFO) << "anchor " << record.name << " reached, but tracking found no pose for it";
  }
  // The anchor's pose stays; its matches still link and triangulate points.
  if (triangulate) Triangulate(index, &attempt);
  registration_order_.push_back(index);
  record.time_ms = timer.ElapsedMilliseconds();
  ++num_done_;
  ReportProgress();
}

bool SequentialRegistrar::AnchorFarFromTracking(const FrameRecord& record) const {
  if (*record.anchor_jump_deg > options_.anchor_yield_rotation_deg) return true;
  const double depth = MedianPointDepth(*model_, record.image_id);
  return depth > 0.0 && *record.anchor_jump > options_.anchor_yield_distance_depth_ratio * depth;
}

long SequentialRegistrar::PriorRoot(size_t index, Mode mode) const {
  const int gap = options_.max_temporal_gap;
  std::optional<size_t> from;
  if (mode == Mode::kRetry) {
    const std::optional<size_t> before = NearestRegistered(index, -1, gap);
    const std::optional<size_t> after = NearestRegistered(index, +1, gap);
    from = before;
    if (!before || (after && *after - index < index - *before)) from = after;
  } else {
    from = NearestRegistered(index, -direction_, gap);
  }
  return from ? frames_[*from].track_root : static_cast<long>(index);
}

void SequentialRegistrar::RetrackFrom(size_t kept, long root) {
  const bool root_is_anchor = frames_[root].anchor;
  long farthest = static_cast<long>(kept);
  size_t num_dropped = 0;
  for (size_t k = 0; k < frames_.size(); ++k) {
    if (k == kept || !frames_[k].registered || frames_[k].track_root != root) continue;
    Deregister(k);
    ++num_dropped;
    const long position = static_cast<long>(k);
    farthest = direction_ > 0 ? std::min(farthest, position) : std::max(farthest, position);
  }
  if (root_is_anchor) frames_[root].record.anchor_check = AnchorCheck::kDropped;
  // Back from the kept anchor over them, as the backward pass does.
  const int forward = direction_;
  direction_ = -forward;
  const RegistrationMethod method =
      forward > 0 ? RegistrationMethod::kBackward : RegistrationMethod::kForward;
  size_t num_registered = 0;
  for (long k = static_cast<long>(kept) - forward; forward > 0 ? k >= farthest : k <= farthest;
       k -= forward) {
    const size_t index = static_cast<size_t>(k);
    if (frames_[index].registered) continue;
    if (RegisterFrame(index, Mode::kTrack, method)) {
      ++num_registered;
    } else if (options_.retry_failed && std::find(pending_retries_.begin(), pending_retries_.end(),
                                                  index) == pending_retries_.end()) {
      pending_retries_.push_back(index);
    }
  }
  direction_ = forward;
  LOG(INFO) << num_dropped << " frames tracked from frame " << root
            << (root_is_anchor ? " (an anchor, now dropped)" : "") << " removed; " << num_registered
            << " registered again from anchor " << frames_[kept].record.name;
}

void SequentialRegistrar::Deregister(size_t index) {
  Frame& frame = frames_[index];
  UnlinkImage(model_, frame.image.image_id, [](point3D_t) { return false; });
  model_->DeleteImage(frame.image.image_id);
  frame.anchor = false;
  frame.registered = false;
  frame.retried = false;
  frame.scene_depth = 0.0;
  frame.track_root = -1;
  frame.confirmed = false;
  frame.record.registered = false;
  frame.record.method = RegistrationMethod::kNone;
  --num_registered_;
  registration_order_.erase(
      std::remove(registration_order_.begin(), registration_order_.end(), index),
      registration_order_.end());
}

void SequentialRegistrar::YieldAnchorToTracking(size_t index, Attempt* attempt) {
  const image_t image_id = frames_[index].image.image_id;
  // Points the anchor leaves with fewer than two observations go (never a
  // reference point: the reference's tracks have two or more).
  UnlinkImage(model_, image_id, [](point3D_t) { return false; });
  Image& image = model_->GetImage(image_id);
  image.cam_from_world = attempt->estimate.cam_from_world;
  std::vector<char> inliers = attempt->estimate.inlier_mask;
  for (size_t i = 0; i < inliers.size(); ++i) {
    if (inliers[i] && !model_->ExistsPoint3D(attempt->correspondences[i].point3D_id))
      inliers[i] = 0;
  }
  LinkPoseInliers(model_, image_id, attempt->correspondences, inliers);
  frames_[index].scene_depth = MedianPointDepth(*model_, image_id);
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

bool SequentialRegistrar::HeldByReference(image_t image_id) const {
  if (options_.min_num_reference_inliers <= 0) return false;
  size_t num_reference = 0;
  for (const Point2D& point2D : model_->GetImage(image_id).points2D) {
    num_reference += point2D.HasPoint3D() && IsReferencePoint(point2D.point3D_id) ? 1 : 0;
  }
  return num_reference >= static_cast<size_t>(options_.min_num_reference_inliers);
}

void SequentialRegistrar::LocalBundleAdjustment() {
  num_since_local_ba_ = 0;
  std::vector<image_t> window;
  std::unordered_set<size_t> seen;
  for (auto it = registration_order_.rbegin();
       it != registration_order_.rend() &&
       seen.size() < static_cast<size_t>(options_.local_ba_window);
       ++it) {
    if (!seen.insert(*it).second) continue;
    const image_t image_id = frames_[*it].image.image_id;
    if (!HeldByReference(image_id)) window.push_back(image_id);
  }
  if (window.empty()) return;
  RegistrationBundleOptions bundle = options_.bundle;
  bundle.solver.max_num_iterations = options_.local_ba_max_iterations;
  bundle.solver.max_outside_observations_per_point = options_.local_ba_max_outside_observations;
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
    if (frame.registered && !HeldByReference(frame.image.image_id)) {
      registered.push_back(frame.image.image_id);
    }
  }
  if (registered.empty()) return;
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
  if (!hooks_.progress) return;
  RegistrationProgress progress;
  progress.num_done = std::min(num_done_, frames_.size());
  progress.num_frames = frames_.size();
  progress.num_registered = num_registered_;
  progress.elapsed_s = elapsed_before_s_ + timer_.ElapsedSeconds();
  hooks_.progress(progress);
}

}  // namespace internal
}  // namespace anchorloc
