// The passes of sequential registration (forward from the earliest anchor,
// backward before it, the retries) and the schedule of its bundle
// adjustments; also the state a checkpoint saves and a resume restores.
#include "sfm/registrar.h"

#include <algorithm>

#include <glog/logging.h>

#include "sfm/drift_correction.h"
#include "sfm/registration_common.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc::internal {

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
  ThrowIfInvalid(options_, "SequentialRegistration options");
  ConformModelToDatabase(database_, "input model", model_);
  const std::unordered_map<std::string, DatabaseImage> by_name = DatabaseImagesByName(database_);
  for (const std::string& name : frame_names) {
    const auto it = by_name.find(name);
    if (it == by_name.end()) {
      ThrowError("frame '", name, "' is not an image of ", database_.path().string());
    }
    AddFrame(it->second);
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
  state_.max_input_point3D_id = MaxPoint3DId(*model_);
  pairs_ = VerifiedPairIndex(database_.ReadVerifiedImagePairs());
  matcher_ = std::make_unique<CandidateMatcher>(&database_, &features_, &pairs_, options_.matching);
  LOG(INFO) << state_.frames.size() << " frames, " << reference.size() << " reference images, "
            << model_->NumPoints3D() << " points, " << pairs_.NumPairs()
            << " verified pairs in the database; the reference's median step is "
            << reference_step_.distance << " (model units) and " << reference_step_.rotation_deg
            << " deg";
}

void SequentialRegistrar::AddFrame(const DatabaseImage& image) {
  if (!frame_of_image_.emplace(image.image_id, state_.frames.size()).second) {
    ThrowError("frame '", image.name, "' is listed twice");
  }
  FrameState frame;
  frame.anchor = model_->ExistsImage(image.image_id);
  frame.registered = frame.anchor;
  frame.record.name = image.name;
  frame.record.image_id = image.image_id;
  if (frame.anchor) {
    frame.record.registered = true;
    frame.record.method = RegistrationMethod::kAnchor;
    frame.scene_depth = MedianPointDepth(*model_, image.image_id);
  }
  images_.push_back(image);
  state_.frames.push_back(std::move(frame));
}

void SequentialRegistrar::StartLive() {
  if (live_started_) ThrowError("the live registration was started before");
  live_started_ = true;
  timer_.Restart();
  StartFromAnchors();
  direction_ = 1;
  RunPass(+1);
  // The backward pass now; the forward one goes on as frames arrive.
  const long forward_next = state_.next_index;
  const int forward_failures = state_.consecutive_failures;
  state_.stage = RegistrationState::Stage::kBackward;
  state_.next_index = static_cast<long>(earliest_anchor_) - 1;
  state_.consecutive_failures = 0;
  direction_ = -1;
  if (options_.backward_pass) RunPass(-1);
  state_.stage = RegistrationState::Stage::kForward;
  state_.next_index = forward_next;
  state_.consecutive_failures = forward_failures;
  direction_ = 1;
}

void SequentialRegistrar::AppendLive(const DatabaseImage& image) {
  if (!live_started_ || state_.stage != RegistrationState::Stage::kForward) {
    ThrowError("frame '", image.name, "' added ",
               live_started_ ? "after the live registration finished" : "before it started");
  }
  if (reference_ids_.count(image.image_id) > 0) {
    ThrowError("frame '", image.name, "' is an image of the reference");
  }
  AddFrame(image);
  const size_t index = state_.frames.size() - 1;
  if (state_.frames[index].anchor) {
    // As StartFromAnchors counts an anchor; the pass checks it against
    // tracking when it gets there.
    state_.frames[index].track_root = static_cast<long>(index);
    state_.registration_order.push_back(index);
    ++state_.num_registered;
  }
  RunPass(+1);
}

SequentialRegistrationSummary SequentialRegistrar::FinishLive() {
  state_.stage = RegistrationState::Stage::kRetries;
  return Finish();
}

SequentialRegistrationSummary SequentialRegistrar::Run() {
  timer_.Restart();
  using Stage = RegistrationState::Stage;
  if (hooks_.resume != nullptr) {
    ResumeFrom(*hooks_.resume);
  } else {
    StartFromAnchors();
  }
  if (state_.stage == Stage::kForward) {
    direction_ = 1;
    RunPass(+1);
    state_.stage = Stage::kBackward;
    state_.next_index = static_cast<long>(earliest_anchor_) - 1;
    state_.consecutive_failures = 0;
  }
  if (state_.stage == Stage::kBackward) {
    direction_ = -1;
    if (options_.backward_pass) RunPass(-1);
    state_.stage = Stage::kRetries;
  }
  return Finish();
}

SequentialRegistrationSummary SequentialRegistrar::Finish() {
  using Stage = RegistrationState::Stage;
  if (state_.stage == Stage::kRetries) {
    if (options_.retry_failed) {
      RetryPending(0, /*all=*/true);
      RetrySandwiched();
    }
    if (options_.retry_weak_frames) RetryWeakFrames();
    state_.stage = Stage::kDone;
  }
  summary_.registration_time_s = state_.elapsed_s + timer_.ElapsedSeconds();
  if (options_.final_ba) FinalBundleAdjustment();
  for (size_t i = 0; i < state_.frames.size(); ++i) {
    summary_.frames.push_back(state_.frames[i].record);
    if (state_.frames[i].registered) DescribePlace(i, &summary_.frames.back());
  }
  summary_.num_registered = state_.num_registered;
  summary_.num_local_bundle_adjustments = state_.num_local_bundle_adjustments;
  for (const point3D_t id : model_->Point3DIds()) {
    summary_.num_new_points += id > state_.max_input_point3D_id ? 1 : 0;
  }
  return std::move(summary_);
}

void SequentialRegistrar::DescribePlace(size_t index, FrameRecord* record) const {
  const FrameState& frame = state_.frames[index];
  if (frame.track_root < 0) return;
  const bool trusted = Trusted(frame.track_root);
  record->confidence = trusted ? TrackConfidence::kTrusted : TrackConfidence::kUnconfirmed;
  const bool anchor = record->method == RegistrationMethod::kAnchor;
  if (anchor) {
    record->state = PlaceState::kAnchor;
  } else if (!trusted) {
    record->state = PlaceState::kUncertain;
  } else if (record->method == RegistrationMethod::kRelocalized) {
    record->state = PlaceState::kRelocalized;
  } else if (record->method == RegistrationMethod::kRetry) {
    record->state = PlaceState::kRetried;
  } else if (record->method == RegistrationMethod::kBridged) {
    record->state = PlaceState::kBridged;
  } else {
    record->state = PlaceState::kTracked;
  }
  // The frame's own alternative (a lost trial), else its track root's.
  const FrameState& root = state_.frames[static_cast<size_t>(frame.track_root)];
  const FrameState& source = frame.rival_ratio > 0.0 ? frame : root;
  double rival_ratio = 0.0;
  if (!trusted && source.rival_ratio > 0.0) {
    rival_ratio = source.rival_ratio;
    record->rival_ratio = rival_ratio;
    record->alternative_center = source.rival_from_world * ProjectionCenter(Pose(index));
  }
  record->place_confidence = PlaceConfidence(record->num_inliers, options_.pose.min_num_inliers,
                                             anchor, trusted, rival_ratio);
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
    if (!seen_by_frame)
      state_.max_reference_point3D_id = std::max(state_.max_reference_point3D_id, point3D_id);
  }
  earliest_anchor_ = state_.frames.size();
  for (size_t i = 0; i < state_.frames.size(); ++i) {
    if (!state_.frames[i].anchor) continue;
    earliest_anchor_ = std::min(earliest_anchor_, i);
    state_.frames[i].track_root = static_cast<long>(i);
    state_.registration_order.push_back(i);
    ++state_.num_registered;
  }
  if (earliest_anchor_ == state_.frames.size()) {
    ThrowError(
        "no frame of the list is registered in the input model: register anchors first "
        "(anchor_register)");
  }
  state_.num_done = 1;  // the earliest anchor; later ones count when the pass reaches them
  state_.stage = RegistrationState::Stage::kForward;
  state_.next_index = static_cast<long>(earliest_anchor_) + 1;
  LOG(INFO) << state_.registration_order.size() << " anchors; the earliest is frame "
            << earliest_anchor_ << " (" << state_.frames[earliest_anchor_].record.name << ")";
}

void SequentialRegistrar::ResumeFrom(const RegistrationState& state) {
  if (state.frames.size() != state_.frames.size()) {
    ThrowError("the checkpoint holds ", state.frames.size(), " frames, the frame list ",
               state_.frames.size(), "; resume with the same frames");
  }
  earliest_anchor_ = images_.size();
  for (size_t i = 0; i < images_.size(); ++i) {
    const FrameState& saved = state.frames[i];
    if (saved.record.name != state_.frames[i].record.name) {
      ThrowError("frame ", i, " is '", state_.frames[i].record.name, "' but the checkpoint has '",
                 saved.record.name, "'; resume with the same frames");
    }
    if (saved.registered != model_->ExistsImage(images_[i].image_id)) {
      ThrowError("checkpoint: frame '", saved.record.name, "' is ",
                 saved.registered ? "registered" : "not registered",
                 " in the state but not so in the model");
    }
    // A dropped anchor still marks where the forward pass began.
    if (saved.anchor || saved.record.anchor_check == AnchorCheck::kDropped) {
      earliest_anchor_ = std::min(earliest_anchor_, i);
    }
  }
  if (earliest_anchor_ == images_.size()) ThrowError("checkpoint: no anchor among the frames");
  state_ = state;
  LOG(INFO) << "resuming at the " << StageName(state_.stage) << " stage, frame "
            << state_.next_index << ": " << state_.num_registered << " of " << state_.frames.size()
            << " frames registered";
}

void SequentialRegistrar::MaybeCheckpoint() {
  if (options_.checkpoint_interval <= 0 || !hooks_.checkpoint) return;
  if (++num_since_checkpoint_ < options_.checkpoint_interval) return;
  num_since_checkpoint_ = 0;
  RegistrationState snapshot = state_;
  snapshot.elapsed_s += timer_.ElapsedSeconds();
  hooks_.checkpoint(*model_, snapshot);
}

void SequentialRegistrar::RunPass(int direction) {
  const RegistrationMethod method =
      direction > 0 ? RegistrationMethod::kForward : RegistrationMethod::kBackward;
  // A registered frame that ends a gap of failures: pieces backwards from it,
  // each from the far end of the one before, while they hold.
  const auto bridge_back = [&](size_t index) {
    if (state_.consecutive_failures < options_.bridge_min_frames ||
        !state_.frames[index].registered) {
      return;
    }
    size_t side = index;
    const size_t window = static_cast<size_t>(options_.bridge_window_frames);
    while (options_.bridge_gaps &&
           (BridgeGap(side, -direction, window) ||
            (options_.bridge_turns && BridgeTurn(side, -direction, window)))) {
      side = RegisteredRunEnd(side, -direction);
    }
    if (options_.track_back_after_gaps) TrackBack(side);
  };
  for (; state_.next_index >= 0 && state_.next_index < static_cast<long>(state_.frames.size());) {
    const size_t index = static_cast<size_t>(state_.next_index);
    state_.next_index += direction;
    if (state_.frames[index].anchor) {
      CheckAnchor(index);
      bridge_back(index);
      state_.consecutive_failures = 0;
      MaybeCheckpoint();
      continue;
    }
    if (state_.frames[index].registered) continue;
    bool registered = RegisterFrame(index, Mode::kTrack, method);
    bool bridged = false;
    if (!registered) {
      ++state_.consecutive_failures;
      // A piece or a turn from the last registered frame, while the frames
      // failed since it (5 to 10) fill a window.
      const std::optional<size_t> side =
          NearestRegistered(index, -direction, options_.bridge_window_frames);
      const size_t num_failed =
          side ? static_cast<size_t>(std::labs(static_cast<long>(index) - static_cast<long>(*side)))
               : 0;
      if (options_.bridge_gaps && side &&
          num_failed >= static_cast<size_t>(options_.bridge_min_frames)) {
        bridged = (BridgeGap(*side, direction, num_failed) ||
                   (options_.bridge_turns && BridgeTurn(*side, direction, num_failed))) &&
                  state_.frames[index].registered;
        registered = bridged;
      }
      if (!registered && options_.relocalize &&
          state_.consecutive_failures >= options_.max_consecutive_failures) {
        registered = RegisterFrame(index, Mode::kRelocalize, RegistrationMethod::kRelocalized);
      }
      if (!registered && options_.relocalize && options_.relocalize_pieces &&
          state_.consecutive_failures >= options_.bridge_window_frames &&
          state_.consecutive_failures % options_.bridge_min_frames == 0 && RelocalizePiece(index)) {
        // No bridging or tracking back from the piece: it is unconfirmed, and
        // frames added behind it would make a copy it landed on harder to
        // revise (seed 5's second build: a piece on the copy, revised from
        // frame 73 unless tracking back had added frames 56 to 62 to it).
        bridged = true;
        registered = state_.frames[index].registered;
      }
    }
    ++state_.num_done;
    if (registered) {
      if (!bridged) bridge_back(index);
      state_.consecutive_failures = 0;
      if (options_.retry_failed) RetryPending(index, /*all=*/false);
    } else if (options_.retry_failed) {
      state_.pending_retries.push_back(index);
    }
    ReportProgress();
    MaybeCheckpoint();
  }
}

size_t SequentialRegistrar::RegisteredRunEnd(size_t index, int step) const {
  long end = static_cast<long>(index);
  while (end + step >= 0 && end + step < static_cast<long>(state_.frames.size()) &&
         state_.frames[static_cast<size_t>(end + step)].registered) {
    end += step;
  }
  return static_cast<size_t>(end);
}

void SequentialRegistrar::TrackBack(size_t index) {
  // Behind the registered frames that `index` ends (bridged ones among them).
  const long side = static_cast<long>(RegisteredRunEnd(index, -direction_));
  const long num_frames = static_cast<long>(state_.frames.size());
  const int forward = direction_;
  direction_ = -forward;
  const RegistrationMethod method =
      direction_ < 0 ? RegistrationMethod::kBackward : RegistrationMethod::kForward;
  size_t num_registered = 0;
  for (long k = side + direction_;
       k >= 0 && k < num_frames && !state_.frames[static_cast<size_t>(k)].registered &&
       RegisterFrame(static_cast<size_t>(k), Mode::kTrack, method);
       k += direction_) {
    ++num_registered;
  }
  direction_ = forward;
  if (num_registered > 0) {
    LOG(INFO) << num_registered << " frames tracked back from "
              << state_.frames[static_cast<size_t>(side)].record.name;
  }
}

bool SequentialRegistrar::RegisterFrame(size_t index, Mode mode, RegistrationMethod method,
                                        bool* dropped) {
  Timer timer;
  if (dropped != nullptr) *dropped = false;
  Attempt attempt = EstimatePose(index, mode);
  FrameRecord& record = state_.frames[index].record;
  if (attempt.success) {
    // A far retry or far tracking starts a track of its own, as a
    // relocalisation.
    const long root = mode == Mode::kRelocalize || attempt.far_retry || attempt.far_track
                          ? static_cast<long>(index)
                          : PriorRoot(index, mode);
    std::vector<image_t> corrected;
    if (mode == Mode::kTrack && attempt.drifted_cam_from_world &&
        options_.correct_drift_on_reacquisition) {
      corrected = CorrectDrift(index, root, &attempt);
    }
    Commit(index, &attempt);
    if (!corrected.empty()) {
      const RegistrationBundleSummary adjusted = AdjustWindow(corrected);
      VLOG(1) << "adjusted the " << corrected.size()
              << " corrected frames: " << adjusted.solve.BriefReport();
    }
    state_.frames[index].track_root = root;
    record.registered = true;
    record.method = method;
    if (mode == Mode::kRetry && options_.drop_contradicted_retries &&
        DropPieceContradictingBothSides(index)) {
      attempt.success = false;
      if (dropped != nullptr) *dropped = true;
    } else {
      if (options_.revise_contradicted_tracks) ReviseContradictedPieces(index);
      if (mode == Mode::kRetry && options_.drop_contradicted_weak_retries &&
          DropWeakRetryContradicted(index)) {
        attempt.success = false;
        if (dropped != nullptr) *dropped = true;
      }
    }
  }
  record.time_ms = timer.ElapsedMilliseconds();
  VLOG(1) << record.name << ": " << (attempt.success ? RegistrationMethodName(method) : "failed")
          << ", " << record.num_inliers << "/" << record.num_correspondences << " inliers";
  return attempt.success;
}

void SequentialRegistrar::RetryPending(size_t current, bool all) {
  // A copy: registering a frame may queue frames (a track registered again)
  // or restore the state (a trial lost), changing the list.
  const std::vector<size_t> pending = state_.pending_retries;
  std::vector<size_t> keep;
  for (const size_t index : pending) {
    const long distance = std::labs(static_cast<long>(current) - static_cast<long>(index));
    if (state_.frames[index].registered || state_.frames[index].retried) continue;
    if (!all && distance < options_.retry_delay) {
      keep.push_back(index);
      continue;
    }
    state_.frames[index].retried = true;
    bool dropped = false;
    if (RegisterFrame(index, Mode::kRetry, RegistrationMethod::kRetry, &dropped)) continue;
    // Still failing: relocalisation by retrieval alone is the last resort
    // (not for a frame whose pose was taken out as contradicted).
    if (options_.relocalize && !dropped) {
      RegisterFrame(index, Mode::kRelocalize, RegistrationMethod::kRelocalized);
    }
  }
  // The frames queued meanwhile (not those of `pending`, done or kept).
  for (const size_t index : state_.pending_retries) {
    if (std::find(pending.begin(), pending.end(), index) == pending.end() &&
        std::find(keep.begin(), keep.end(), index) == keep.end()) {
      keep.push_back(index);
    }
  }
  state_.pending_retries = std::move(keep);
}

void SequentialRegistrar::RetrySandwiched() {
  std::vector<char> tried(state_.frames.size(), 0);
  for (bool registered_any = true; registered_any;) {
    registered_any = false;
    for (size_t index = 0; index < state_.frames.size(); ++index) {
      if (state_.frames[index].registered || tried[index] || !Sandwiched(index)) continue;
      tried[index] = 1;
      registered_any |= RegisterFrame(index, Mode::kRetry, RegistrationMethod::kRetry);
    }
  }
}

void SequentialRegistrar::RetryWeakFrames() {
  // The candidates, all chosen before any is registered again: a frame
  // registered again is not a gap filled for its neighbour.
  const auto& order = state_.registration_order;
  const auto position = [&order](size_t k) {
    return std::find(order.begin(), order.end(), k) - order.begin();
  };
  std::vector<size_t> weak;
  for (size_t index = 0; index < state_.frames.size(); ++index) {
    const FrameState& frame = state_.frames[index];
    const RegistrationMethod method = frame.record.method;
    if (!frame.registered || frame.anchor || frame.held ||
        (method != RegistrationMethod::kForward && method != RegistrationMethod::kBackward) ||
        frame.record.num_inliers >= static_cast<size_t>(options_.weak_frame_max_inliers)) {
      continue;
    }
    // The frame it was tracked from would be this one, had it been registered
    // then: forward the one before, backward the one after.
    const long from = static_cast<long>(index) + (method == RegistrationMethod::kForward ? -1 : 1);
    if (from < 0 || from >= static_cast<long>(state_.frames.size())) continue;
    const FrameState& other = state_.frames[static_cast<size_t>(from)];
    if (other.registered &&
        (other.record.method == RegistrationMethod::kRetry ||
         other.record.method == RegistrationMethod::kRelocalized) &&
        position(static_cast<size_t>(from)) > position(index)) {
      weak.push_back(index);
    }
  }
  for (const size_t index : weak) {
    const size_t old_inliers = state_.frames[index].record.num_inliers;
    const std::string name = state_.frames[index].record.name;
    Snapshot before = TakeSnapshot();
    Deregister(index);
    if (RegisterFrame(index, Mode::kRetry, RegistrationMethod::kRetry) &&
        state_.frames[index].record.num_inliers > old_inliers) {
      LOG(INFO) << name << ": tracked across a gap with " << old_inliers
                << " inliers, registered again with " << state_.frames[index].record.num_inliers
                << " once the gap was filled";
      ++summary_.num_weak_frames_replaced;
      continue;
    }
    Restore(std::move(before));
  }
}

SequentialRegistrar::Snapshot SequentialRegistrar::TakeSnapshot() const {
  return Snapshot{*model_, state_, summary_};
}

void SequentialRegistrar::Restore(Snapshot snapshot) {
  *model_ = std::move(snapshot.model);
  // Assigned, not moved: the frames' storage stays where callers' references
  // into it point (the frame count never changes).
  state_ = snapshot.state;
  summary_ = std::move(snapshot.summary);
}

std::vector<image_t> SequentialRegistrar::CorrectDrift(size_t index, long root, Attempt* attempt) {
  // The frames behind `index` in pass order, back to the first the
  // reference holds (over gaps the motion prior spans).
  std::vector<image_t> segment;
  std::optional<image_t> start;
  for (std::optional<size_t> i = NearestRegistered(index, -direction_, options_.max_temporal_gap);
       i; i = NearestRegistered(*i, -direction_, options_.max_temporal_gap)) {
    const FrameState& frame = state_.frames[*i];
    if (frame.track_root != root) break;
    const image_t image_id = images_[*i].image_id;
    if (frame.anchor || frame.held || HeldByReference(image_id)) {
      start = image_id;
      break;
    }
    segment.push_back(image_id);
  }
  const std::string& name = state_.frames[index].record.name;
  if (!start || segment.empty()) {
    VLOG(1) << name << ": re-acquired by the reference, no held frame behind to correct from";
    return {};
  }
  std::reverse(segment.begin(), segment.end());
  const DriftCorrection correction =
      SpreadDriftCorrection(*start, segment, *attempt->drifted_cam_from_world,
                            attempt->estimate.cam_from_world, state_.max_input_point3D_id, model_);
  // The reference's points the corrected frames see again (their drifted
  // poses left them), from their verified matches with reference images.
  size_t num_relinked = 0;
  for (const image_t image_id : segment) {
    const size_t frame = frame_of_image_.at(image_id);
    std::vector<Correspondence2D3D> reference;
    for (const Correspondence2D3D& c : PooledCorrespondences(frame)) {
      if (IsReferenceCorrespondence(c)) reference.push_back(c);
    }
    const Attempt relinked =
        AttemptAtPose(frame, model_->GetImage(image_id).cam_from_world, std::move(reference));
    num_relinked +=
        LinkPoseInliers(model_, image_id, relinked.correspondences, relinked.estimate.inlier_mask);
  }
  VLOG(1) << name << ": " << num_relinked << " reference observations linked again";
  // The frame's inliers among the moved points, at its re-acquired pose.
  const size_t num_before = attempt->estimate.num_inliers;
  Attempt moved =
      AttemptAtPose(index, attempt->estimate.cam_from_world, std::move(attempt->correspondences));
  attempt->correspondences = std::move(moved.correspondences);
  attempt->estimate.inlier_mask = std::move(moved.estimate.inlier_mask);
  attempt->estimate.num_inliers = moved.estimate.num_inliers;
  attempt->estimate.mean_reproj_error_px = moved.estimate.mean_reproj_error_px;
  FrameRecord& record = state_.frames[index].record;
  record.num_inliers = attempt->estimate.num_inliers;
  record.mean_reproj_error_px = attempt->estimate.mean_reproj_error_px;
  LOG(INFO) << name << ": re-acquired by the reference " << correction.shift
            << " (model units) and " << correction.rotation_deg
            << " deg from its tracked pose; the correction spread over the "
            << correction.num_images << " frames since " << model_->GetImage(*start).name << " and "
            << correction.num_points << " points; " << num_before << " -> " << record.num_inliers
            << " inliers";
  return segment;
}

RegistrationBundleSummary SequentialRegistrar::AdjustWindow(const std::vector<image_t>& frames) {
  RegistrationBundleOptions bundle = options_.bundle;
  bundle.solver.max_num_iterations = options_.local_ba_max_iterations;
  bundle.solver.max_outside_observations_per_point = options_.local_ba_max_outside_observations;
  const point3D_t max_input = state_.max_input_point3D_id;
  return AdjustRegisteredFrames(
      model_, frames, [max_input](point3D_t id) { return id <= max_input; }, bundle, {},
      &features_);
}

void SequentialRegistrar::Commit(size_t index, Attempt* attempt) {
  FrameState& frame = state_.frames[index];
  const DatabaseImage& image = images_[index];
  const std::shared_ptr<const KeypointPositionList> keypoints = features_.Keypoints(image.image_id);
  AddRegisteredImage(image, *keypoints, attempt->estimate.cam_from_world, model_);
  LinkPoseInliers(model_, image.image_id, attempt->correspondences, attempt->estimate.inlier_mask);
  frame.registered = true;
  ++state_.num_registered;
  if (options_.triangulate) Triangulate(index, attempt);
  if (options_.record_computed_matches) RecordComputedMatches(index, attempt->matches);
  frame.scene_depth = MedianPointDepth(*model_, image.image_id);
  state_.registration_order.push_back(index);
  if (++state_.num_since_local_ba >= options_.local_ba_interval) LocalBundleAdjustment();
}

bool SequentialRegistrar::IsReferencePoint(point3D_t point3D_id) const {
  return point3D_id <= state_.max_reference_point3D_id;
}

bool SequentialRegistrar::IsReferenceCorrespondence(
    const Correspondence2D3D& correspondence) const {
  return correspondence.from_reference_image && IsReferencePoint(correspondence.point3D_id);
}

point3D_t SequentialRegistrar::MaxProposedPoint3DId(image_t image_id) const {
  return reference_ids_.count(image_id) > 0 ? state_.max_input_point3D_id : kInvalidPoint3DId;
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
  state_.num_since_local_ba = 0;
  std::vector<image_t> window;
  std::unordered_set<size_t> seen;
  for (auto it = state_.registration_order.rbegin();
       it != state_.registration_order.rend() &&
       seen.size() < static_cast<size_t>(options_.local_ba_window);
       ++it) {
    if (!seen.insert(*it).second) continue;
    const image_t image_id = images_[*it].image_id;
    if (state_.frames[*it].held) continue;
    if (options_.local_ba_refines_held_poses || !HeldByReference(image_id)) {
      window.push_back(image_id);
    }
  }
  if (window.empty()) return;
  const RegistrationBundleSummary result = AdjustWindow(window);
  ++state_.num_local_bundle_adjustments;
  VLOG(1) << "windowed BA over " << window.size() << " frames: " << result.solve.BriefReport();
}

void SequentialRegistrar::FinalBundleAdjustment() {
  Timer timer;
  std::vector<image_t> registered;
  for (size_t i = 0; i < images_.size(); ++i) {
    const image_t image_id = images_[i].image_id;
    if (state_.frames[i].registered && !state_.frames[i].held &&
        (options_.final_ba_refines_held_poses || !HeldByReference(image_id))) {
      registered.push_back(image_id);
    }
  }
  if (registered.empty()) return;
  RegistrationBundleOptions bundle = options_.bundle;
  bundle.solver.max_num_iterations = options_.final_ba_max_iterations;
  const point3D_t max_input = state_.max_input_point3D_id;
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
      model_, registered,
      [max_input, this](point3D_t id) {
        if (options_.final_ba_refines_reference_points) return false;
        return options_.final_ba_refines_anchor_points ? IsReferencePoint(id) : id <= max_input;
      },
      bundle, variable_cameras, &features_);
  summary_.final_ba_time_s = timer.ElapsedSeconds();
  LOG(INFO) << "final bundle adjustment over " << registered.size()
            << " frames: " << summary_.final_bundle.solve.BriefReport() << "; "
            << summary_.final_bundle.num_filtered_observations << " observations filtered";
}

void SequentialRegistrar::ReportProgress() {
  if (!hooks_.progress) return;
  RegistrationProgress progress;
  progress.num_done = std::min(state_.num_done, state_.frames.size());
  progress.num_frames = state_.frames.size();
  progress.num_registered = state_.num_registered;
  progress.elapsed_s = state_.elapsed_s + timer_.ElapsedSeconds();
  hooks_.progress(progress);
}

}  // namespace anchorloc::internal
