// Anchors met by tracking: each is compared with the pose tracking finds
// for it; an anchor that agrees confirms the tracking it ends, one that
// disagrees yields to confirmed tracking or has unconfirmed tracking redone
// from it (the frames tracked from that root removed and registered again).
#include <algorithm>

#include <glog/logging.h>

#include "sfm/registrar.h"
#include "sfm/registration_common.h"
#include "util/error.h"

namespace anchorloc::internal {

void SequentialRegistrar::CheckAnchor(size_t index) {
  Timer timer;
  Attempt attempt = EstimatePose(index, Mode::kAnchorCheck);
  FrameState& frame = state_.frames[index];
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
      state_.frames[root].confirmed = true;
      LOG(INFO) << jump << "; tracking continues from the anchor";
    } else if (!options_.anchors_yield_to_tracking) {
      record.anchor_check = AnchorCheck::kKept;
      LOG(WARNING) << jump << ", beyond the bounds; tracking continues from the anchor";
    } else if (state_.frames[root].confirmed) {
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
      RetrackFrom(index, root, -direction_);
      triangulate = false;  // the attempt's partners are gone; the new ones used it
    }
  } else {
    record.anchor_check = AnchorCheck::kNoTrackedPose;
    LOG(INFO) << "anchor " << record.name << " reached, but tracking found no pose for it";
    // The anchor may be out of reach of an untrusted track before it.
    if (options_.revise_contradicted_tracks && options_.anchors_yield_to_tracking) {
      const size_t num_before = summary_.num_revisions;
      ReviseContradictedPieces(index);
      if (summary_.num_revisions != num_before) triangulate = false;  // its partners went
    }
  }
  // The anchor's pose stays; its matches still link and triangulate points.
  if (triangulate) Triangulate(index, &attempt);
  state_.registration_order.push_back(index);
  record.time_ms = timer.ElapsedMilliseconds();
  ++state_.num_done;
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
  return from ? state_.frames[*from].track_root : static_cast<long>(index);
}

void SequentialRegistrar::RetrackFrom(size_t kept, long root, int step) {
  const bool root_is_anchor = state_.frames[root].anchor;
  long farthest = static_cast<long>(kept);
  size_t num_dropped = 0;
  for (size_t k = 0; k < state_.frames.size(); ++k) {
    if (k == kept || !state_.frames[k].registered || state_.frames[k].track_root != root) continue;
    Deregister(k);
    ++num_dropped;
    const long position = static_cast<long>(k);
    farthest = step < 0 ? std::min(farthest, position) : std::max(farthest, position);
  }
  if (root_is_anchor) state_.frames[root].record.anchor_check = AnchorCheck::kDropped;
  // From `kept` over them, as a pass in that direction does.
  const int forward = direction_;
  direction_ = step;
  const RegistrationMethod method =
      step < 0 ? RegistrationMethod::kBackward : RegistrationMethod::kForward;
  size_t num_registered = 0;
  for (long k = static_cast<long>(kept) + step; step < 0 ? k >= farthest : k <= farthest;
       k += step) {
    const size_t index = static_cast<size_t>(k);
    if (state_.frames[index].registered) continue;
    if (RegisterFrame(index, Mode::kTrack, method)) {
      ++num_registered;
    } else if (options_.retry_failed &&
               std::find(state_.pending_retries.begin(), state_.pending_retries.end(), index) ==
                   state_.pending_retries.end()) {
      state_.pending_retries.push_back(index);
    }
  }
  direction_ = forward;
  LOG(INFO) << num_dropped << " frames tracked from frame " << root
            << (root_is_anchor ? " (an anchor, now dropped)" : "") << " removed; " << num_registered
            << " registered again from anchor " << state_.frames[kept].record.name;
}

size_t SequentialRegistrar::ReferenceSupport(const std::vector<size_t>& frames) const {
  size_t support = 0;
  for (const size_t k : frames) {
    if (!state_.frames[k].registered) continue;
    for (const Point2D& point2D : model_->GetImage(images_[k].image_id).points2D) {
      support += point2D.HasPoint3D() && IsReferencePoint(point2D.point3D_id) ? 1 : 0;
    }
  }
  return support;
}

bool SequentialRegistrar::Trusted(long root) const {
  return root >= 0 && (state_.frames[root].anchor || state_.frames[root].confirmed);
}

void SequentialRegistrar::ReviseContradictedPieces(size_t index) {
  if (revising_) return;
  revising_ = true;
  for (const int side : {-direction_, direction_}) {
    const std::optional<Contradiction> contradicted = ContradictingNeighbor(index, side);
    if (!contradicted) continue;
    const size_t neighbor = contradicted->neighbor;
    const MotionCheckResult& check = contradicted->check;
    const long root = state_.frames[neighbor].track_root;
    if (root == state_.frames[index].track_root || Trusted(root)) continue;
    std::vector<size_t> piece;
    for (size_t k = 0; k < state_.frames.size(); ++k) {
      if (k != index && state_.frames[k].registered && state_.frames[k].track_root == root) {
        piece.push_back(k);
      }
    }
    const size_t old_support = ReferenceSupport(piece);
    const std::string contradiction = StrCat(
        state_.frames[index].record.name, " is ", check.translation_change, " (model units) and ",
        check.rotation_change_deg, " deg from where ", state_.frames[neighbor].record.name,
        " predicts it (at most ", check.translation_bound, " and ", check.rotation_bound_deg,
        " deg); the ", piece.size(), " frames tracked from ", state_.frames[root].record.name,
        " (no anchor confirmed them; ", old_support, " reference observations)");
    // The trial, undone unless it registers as many frames, observing more
    // reference points. (Its registrations revise nothing and drop nothing:
    // of the summary, only the computed matches change.)
    Snapshot before = TakeSnapshot();
    RetrackFrom(index, root, side);
    size_t num_again = 0;
    for (const size_t k : piece) num_again += state_.frames[k].registered ? 1 : 0;
    const size_t new_support = ReferenceSupport(piece);
    // Registered again where they were, the piece still contradicts
    // `index`: it stands on its own, and the trial proved nothing.
    const bool resolved =
        !options_.revision_must_resolve_contradiction || !ContradictingNeighbor(index, side);
    if (num_again >= piece.size() && resolved &&
        static_cast<double>(new_support) >
            options_.revision_min_support_ratio * static_cast<double>(old_support)) {
      LOG(WARNING) << contradiction << " were registered again from it, " << num_again
                   << " of them, with " << new_support << " reference observations";
      ++summary_.num_revisions;
      continue;
    }
    // Where the trial put the piece's frames: their alternative, reported.
    std::vector<std::optional<Rigid3d>> trial_poses;
    for (const size_t k : piece) {
      trial_poses.push_back(state_.frames[k].registered ? std::optional(Pose(k)) : std::nullopt);
    }
    Restore(std::move(before));
    for (size_t p = 0; p < piece.size(); ++p) {
      if (!trial_poses[p]) continue;
      FrameState& frame = state_.frames[piece[p]];
      frame.rival_ratio =
          static_cast<double>(new_support) / static_cast<double>(std::max<size_t>(old_support, 1));
      frame.rival_from_world = trial_poses[p]->Inverse() * Pose(piece[p]);
    }
    VLOG(1) << contradiction << " stay: registered again from it, " << num_again << " of them had "
            << new_support << " reference observations";
    ++summary_.num_revision_trials_lost;
  }
  revising_ = false;
}

std::optional<SequentialRegistrar::Contradiction> SequentialRegistrar::ContradictingNeighbor(
    size_t index, int side) const {
  const std::optional<size_t> neighbor = NearestRegistered(index, side, options_.max_temporal_gap);
  if (!neighbor) return std::nullopt;
  const MotionCheckResult check =
      CheckMotion(PriorFromSide(index, *neighbor), Pose(index), options_.motion);
  if (check.plausible) return std::nullopt;
  return Contradiction{*neighbor, check};
}

bool SequentialRegistrar::DropWeakRetryContradicted(size_t index) {
  const FrameRecord& record = state_.frames[index].record;
  if (record.num_inliers >= static_cast<size_t>(options_.weak_frame_max_inliers)) return false;
  // A retry other frames were tracked from (a far retry's own track) stays:
  // taking it out would leave them rooted nowhere.
  for (size_t k = 0; k < state_.frames.size(); ++k) {
    if (k != index && state_.frames[k].registered &&
        state_.frames[k].track_root == static_cast<long>(index)) {
      return false;
    }
  }
  for (const int side : {-1, +1}) {
    const std::optional<Contradiction> contradicted = ContradictingNeighbor(index, side);
    if (!contradicted) continue;
    const MotionCheckResult& check = contradicted->check;
    LOG(WARNING) << record.name << " (a retry, " << record.num_inliers << " inliers) is "
                 << check.translation_change << " (model units) and " << check.rotation_change_deg
                 << " deg from where " << state_.frames[contradicted->neighbor].record.name
                 << " predicts it (at most " << check.translation_bound << " and "
                 << check.rotation_bound_deg << " deg); taken out";
    Deregister(index);
    ++summary_.num_retried_frames_dropped;
    return true;
  }
  return false;
}

bool SequentialRegistrar::DropPieceContradictingBothSides(size_t index) {
  if (revising_) return false;
  const int max_gap = options_.max_velocity_gap;
  size_t first = index;
  size_t last = index;
  for (std::optional<size_t> k; (k = NearestRegistered(first, -1, max_gap));) first = *k;
  for (std::optional<size_t> k; (k = NearestRegistered(last, +1, max_gap));) last = *k;
  std::vector<size_t> piece;
  for (size_t k = first; k <= last; ++k) {
    if (!state_.frames[k].registered) continue;
    if (state_.frames[k].record.method != RegistrationMethod::kRetry) return false;
    piece.push_back(k);
  }
  if (piece.size() < 2) return false;  // no motion of its own
  const std::optional<size_t> before = NearestRegistered(first, -1, options_.max_temporal_gap);
  const std::optional<size_t> after = NearestRegistered(last, +1, options_.max_temporal_gap);
  if (!before || !after) return false;
  // Each side predicted from the piece's end next to it.
  const MotionPrior before_from_piece = PriorFromSide(*before, first);
  const MotionPrior after_from_piece = PriorFromSide(*after, last);
  if (!PieceContradictsBothSides(before_from_piece, Pose(*before), after_from_piece, Pose(*after),
                                 options_.motion)) {
    return false;
  }
  const MotionCheckResult at_first = CheckMotion(before_from_piece, Pose(*before), options_.motion);
  const MotionCheckResult at_last = CheckMotion(after_from_piece, Pose(*after), options_.motion);
  LOG(WARNING) << "the " << piece.size() << " retried frames " << state_.frames[first].record.name
               << " to " << state_.frames[last].record.name
               << " reach neither side: " << state_.frames[*before].record.name << " is "
               << at_first.translation_change << " (model units) and "
               << at_first.rotation_change_deg << " deg from where they predict it (at most "
               << at_first.translation_bound << " model units), "
               << state_.frames[*after].record.name << " " << at_last.translation_change << " and "
               << at_last.rotation_change_deg << " deg (at most " << at_last.translation_bound
               << "); taken out, and the gap's frames are not retried again";
  for (const size_t k : piece) Deregister(k);
  // The gap's interpolation is not to be trusted: none of its frames is
  // retried again.
  for (size_t k = *before + 1; k < *after; ++k) state_.frames[k].retried = true;
  summary_.num_retried_frames_dropped += piece.size();
  return true;
}

void SequentialRegistrar::Deregister(size_t index) {
  FrameState& frame = state_.frames[index];
  UnlinkImage(model_, images_[index].image_id, [](point3D_t) { return false; });
  model_->DeleteImage(images_[index].image_id);
  frame.anchor = false;
  frame.registered = false;
  frame.retried = false;
  frame.scene_depth = 0.0;
  frame.track_root = -1;
  frame.confirmed = false;
  frame.held = false;
  frame.record.registered = false;
  frame.record.method = RegistrationMethod::kNone;
  --state_.num_registered;
  state_.registration_order.erase(
      std::remove(state_.registration_order.begin(), state_.registration_order.end(), index),
      state_.registration_order.end());
}

void SequentialRegistrar::YieldAnchorToTracking(size_t index, Attempt* attempt) {
  const image_t image_id = images_[index].image_id;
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
  state_.frames[index].scene_depth = MedianPointDepth(*model_, image_id);
}

}  // namespace anchorloc::internal
