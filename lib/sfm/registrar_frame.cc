// One frame of sequential registration: its motion prior, candidates,
// matches, 2D-3D correspondences, pose and triangulation (nothing is
// committed to the model here but the triangulated points).
#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "estimators/triangulation.h"
#include "sfm/correspondences.h"
#include "sfm/registrar.h"
#include "sfm/registration_common.h"
#include "sfm/retrieval_candidates.h"
#include "util/error.h"

namespace anchorloc::internal {

const Rigid3d& SequentialRegistrar::Pose(size_t index) const {
  return model_->GetImage(images_[index].image_id).cam_from_world;
}

std::optional<size_t> SequentialRegistrar::NearestRegistered(size_t index, int step,
                                                             int max_gap) const {
  for (int d = 1; d <= max_gap; ++d) {
    const long j = static_cast<long>(index) + step * d;
    if (j < 0 || j >= static_cast<long>(state_.frames.size())) break;
    if (state_.frames[static_cast<size_t>(j)].registered) return static_cast<size_t>(j);
  }
  return std::nullopt;
}

MotionPrior SequentialRegistrar::PriorFromSide(size_t index, size_t last) const {
  MotionPrior prior;
  prior.predicted_cam_from_world = Pose(last);
  prior.num_steps = std::abs(static_cast<double>(index) - static_cast<double>(last));
  prior.scene_depth = state_.frames[last].scene_depth;
  // The registered frame before `last`, seen from `index`, gives the velocity.
  const int away = last < index ? -1 : 1;
  const std::optional<size_t> previous = NearestRegistered(last, away, options_.max_velocity_gap);
  if (previous) {
    const double gap = std::abs(static_cast<double>(last) - static_cast<double>(*previous));
    prior.predicted_cam_from_world =
        ExtrapolatePose(Pose(*previous), Pose(last), prior.num_steps / gap);
    prior.speed = CenterDistance(Pose(*previous), Pose(last)) / gap;
    prior.angular_speed_deg = RotationDifferenceDeg(Pose(*previous), Pose(last)) / gap;
  } else {
    // The first frames of a track (after an anchor or a relocalised frame):
    // the reference's step stands in for the unknown speed, with no
    // extrapolation.
    prior.speed = reference_step_.distance;
    prior.angular_speed_deg = reference_step_.rotation_deg;
  }
  return prior;
}

std::optional<MotionPrior> SequentialRegistrar::MakePrior(size_t index, Mode mode) const {
  const int gap = options_.max_temporal_gap;
  switch (mode) {
    case Mode::kRelocalize: return std::nullopt;
    case Mode::kTrack:
    case Mode::kAnchorCheck: {
      const std::optional<size_t> last = NearestRegistered(index, -direction_, gap);
      if (!last) return std::nullopt;
      return PriorFromSide(index, *last);
    }
    case Mode::kRetry: {
      const std::optional<size_t> before = NearestRegistered(index, -1, gap);
      const std::optional<size_t> after = NearestRegistered(index, +1, gap);
      // Between two sides more than twice retry_max_near_steps apart, the
      // nearer one's own prediction: an interpolation across a long gap
      // assumes the probe went straight, and where it went out and back a
      // repeated part can sit on it (the faint dash's frame 57, 5 frames
      // from a side that tracking back had just registered, 33 from the
      // other: 35 inliers on a copy 41 mm off).
      if (before && after &&
          *after - *before > static_cast<size_t>(2 * options_.retry_max_near_steps)) {
        return PriorFromSide(index, index - *before <= *after - index ? *before : *after);
      }
      if (before && after) {
        MotionPrior prior;
        const double span = static_cast<double>(*after - *before);
        prior.predicted_cam_from_world =
            InterpolatePose(Pose(*before), Pose(*after), (index - *before) / span);
        prior.speed = CenterDistance(Pose(*before), Pose(*after)) / span;
        prior.angular_speed_deg = RotationDifferenceDeg(Pose(*before), Pose(*after)) / span;
        prior.num_steps = static_cast<double>(std::min(index - *before, *after - index));
        prior.scene_depth =
            0.5 * (state_.frames[*before].scene_depth + state_.frames[*after].scene_depth);
        return prior;
      }
      if (before) return PriorFromSide(index, *before);
      if (after) return PriorFromSide(index, *after);
      return std::nullopt;
    }
  }
  return std::nullopt;
}

bool SequentialRegistrar::FarRetry(const MotionPrior& retry_prior) const {
  return retry_prior.num_steps > static_cast<double>(options_.retry_max_near_steps);
}

bool SequentialRegistrar::Sandwiched(size_t index) const {
  const int span = options_.sandwich_max_span;
  const std::optional<size_t> before = NearestRegistered(index, -1, span - 1);
  if (!before) return false;
  const std::optional<size_t> after =
      NearestRegistered(index, +1, span - static_cast<int>(index - *before));
  if (!after) return false;
  const long before_root = state_.frames[*before].track_root;
  const long after_root = state_.frames[*after].track_root;
  if (before_root < 0 || after_root < 0) return false;
  if (before_root == after_root) return true;
  // Two tracks that agree across the gap: each side is a plausible motion
  // from the other (a relocalisation back onto the path the track was on).
  return options_.sandwich_across_agreeing_tracks &&
         CheckMotion(PriorFromSide(*after, *before), Pose(*after), options_.motion).plausible &&
         CheckMotion(PriorFromSide(*before, *after), Pose(*before), options_.motion).plausible;
}

std::optional<MotionPrior> SequentialRegistrar::GapPrior(size_t index) const {
  const int num_frames = static_cast<int>(state_.frames.size());
  std::optional<size_t> last = NearestRegistered(index, -direction_, num_frames);
  if (!last) last = NearestRegistered(index, direction_, num_frames);
  if (!last) return std::nullopt;
  return PriorFromSide(index, *last);
}

std::vector<FrameCandidate> SequentialRegistrar::SelectCandidates(size_t index,
                                                                  const MotionPrior* prior,
                                                                  Mode mode,
                                                                  const MotionPrior* gap_prior) {
  std::vector<FrameCandidate> candidates;
  std::unordered_set<image_t> chosen;
  auto add = [&](image_t image_id, CandidateKind kind) {
    if (chosen.insert(image_id).second) {
      candidates.push_back({image_id, kind, MaxProposedPoint3DId(image_id)});
    }
  };
  const bool tracking = prior != nullptr && mode != Mode::kRelocalize;
  if (tracking && options_.use_spatial_candidates) {
    for (const SpatialNeighbor& neighbor : reference_index_->Nearest(
             prior->predicted_cam_from_world, static_cast<size_t>(options_.num_spatial_neighbors),
             options_.spatial_max_angle_deg, static_cast<size_t>(options_.spatial_num_searched))) {
      add(neighbor.image_id, CandidateKind::kSpatial);
    }
  }
  if (gap_prior != nullptr && options_.use_spatial_candidates) {
    // Orientation is less certain after a gap: a right angle from the
    // prediction's axis, three times the tracking count.
    for (const SpatialNeighbor& neighbor :
         reference_index_->Nearest(gap_prior->predicted_cam_from_world,
                                   3 * static_cast<size_t>(options_.num_spatial_neighbors), 90.0,
                                   3 * static_cast<size_t>(options_.spatial_num_searched))) {
      add(neighbor.image_id, CandidateKind::kSpatial);
    }
  }
  if (options_.use_retrieval_candidates || mode == Mode::kRelocalize) {
    for (const image_t other :
         RetrievalCandidates(images_[index].image_id, pairs_, retrieval_, reference_ids_,
                             static_cast<size_t>(options_.num_retrieval_candidates))) {
      add(other, CandidateKind::kRetrieval);
    }
  }
  if (tracking && options_.use_temporal_candidates) {
    size_t num = 0;
    for (int d = 1; d <= options_.max_temporal_gap &&
                    num < static_cast<size_t>(options_.num_temporal_neighbors);
         ++d) {
      for (const int step : {-direction_, direction_}) {
        const long j = static_cast<long>(index) + step * d;
        if (j < 0 || j >= static_cast<long>(state_.frames.size())) continue;
        if (!state_.frames[static_cast<size_t>(j)].registered) continue;
        if (num >= static_cast<size_t>(options_.num_temporal_neighbors)) break;
        add(images_[static_cast<size_t>(j)].image_id, CandidateKind::kTemporal);
        ++num;
      }
    }
  }
  return candidates;
}

bool SequentialRegistrar::TurnSeenByTracking(size_t index, const FramePoseEstimate& estimate,
                                             const std::vector<CandidateMatches>& matches,
                                             double max_error_px) {
  const CandidateMatches* nearest = nullptr;
  size_t nearest_index = 0;
  const auto distance = [index](size_t other) {
    return index > other ? index - other : other - index;
  };
  for (const CandidateMatches& candidate : matches) {
    if (candidate.kind != CandidateKind::kTemporal) continue;
    const auto it = frame_of_image_.find(candidate.image_id);
    if (it == frame_of_image_.end() || !state_.frames[it->second].registered) continue;
    if (!nearest || distance(it->second) < distance(nearest_index)) {
      nearest = &candidate;
      nearest_index = it->second;
    }
  }
  if (nearest == nullptr) return false;
  // The points the nearest frame sees through its matches with this one.
  CorrespondenceCollector collector;
  collector.AddMatches(*model_, nearest->image_id, nearest->matches, false,
                       MaxProposedPoint3DId(nearest->image_id));
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  CorrespondencePoints(*model_, *features_.Keypoints(images_[index].image_id), collector.Resolve(1),
                       &points2D, &points3D);
  if (points2D.size() < static_cast<size_t>(options_.turn_check_min_num_points)) return false;
  FramePoseEstimate trial{estimate.cam_from_world, {}, 0, 0.0};
  CountInliers(model_->GetCamera(images_[index].camera_id), points2D, points3D, max_error_px,
               &trial);
  const double share =
      static_cast<double>(trial.num_inliers) / static_cast<double>(points2D.size());
  VLOG(1) << images_[index].name << ": " << trial.num_inliers << " of the " << points2D.size()
          << " points of " << images_[nearest_index].name << " it matches fit the pose";
  return share >= options_.turn_check_min_inlier_share;
}

SequentialRegistrar::Attempt SequentialRegistrar::EstimatePose(size_t index, Mode mode) {
  Attempt attempt;
  FrameState& frame = state_.frames[index];
  FrameRecord& record = frame.record;
  record.num_spatial = record.num_retrieval = record.num_temporal = 0;
  record.num_correspondences = record.num_inliers = 0;
  record.mean_reproj_error_px = 0.0;
  record.prior_gated = false;
  const std::optional<MotionPrior> prior = MakePrior(index, mode);
  if (mode != Mode::kRelocalize && !prior) return attempt;
  const std::optional<MotionPrior> gap_prior =
      mode == Mode::kRelocalize && options_.bounded_relocalization ? GapPrior(index) : std::nullopt;
  const std::vector<FrameCandidate> candidates =
      SelectCandidates(index, prior ? &*prior : nullptr, mode, gap_prior ? &*gap_prior : nullptr);
  const DatabaseImage& image = images_[index];
  AddCameraIfMissing(database_, image.camera_id, model_,
                     options_.intrinsics_from_reference ? &reference_list_ : nullptr);
  const Camera& camera = model_->GetCamera(image.camera_id);
  attempt.matches = matcher_->Match(*model_, image.image_id, camera, candidates,
                                    prior ? &prior->predicted_cam_from_world : nullptr);
  CorrespondenceCollector collector;
  for (const CandidateMatches& candidate : attempt.matches) {
    switch (candidate.kind) {
      case CandidateKind::kSpatial: ++record.num_spatial; break;
      case CandidateKind::kRetrieval: ++record.num_retrieval; break;
      case CandidateKind::kTemporal: ++record.num_temporal; break;
      case CandidateKind::kListed: break;
    }
    collector.AddMatches(*model_, candidate.image_id, candidate.matches,
                         candidate.kind != CandidateKind::kTemporal,
                         MaxProposedPoint3DId(candidate.image_id));
  }
  attempt.correspondences =
      collector.Resolve(static_cast<size_t>(options_.max_correspondences_per_keypoint));
  record.num_correspondences = attempt.correspondences.size();
  const std::shared_ptr<const KeypointPositionList> keypoints = features_.Keypoints(image.image_id);
  FramePoseOptions pose_options = options_.pose;
  std::optional<FramePoseEstimate> estimate;
  attempt.far_retry = mode == Mode::kRetry && FarRetry(*prior);
  attempt.far_track = mode == Mode::kTrack && options_.far_tracking_starts_track &&
                      prior->num_steps > static_cast<double>(options_.bridge_window_frames);
  if (attempt.far_retry || attempt.far_track) {
    pose_options.min_num_inliers = static_cast<size_t>(options_.relocalization_min_num_inliers);
  }
  // A retry between two frames of one track: fewer inliers, and a pose near
  // the interpolation between them.
  std::optional<MotionCheckOptions> sandwich_motion;
  if (mode == Mode::kRetry && Sandwiched(index)) {
    pose_options.min_num_inliers = std::min(pose_options.min_num_inliers,
                                            static_cast<size_t>(options_.sandwich_min_num_inliers));
    sandwich_motion = options_.motion;
    sandwich_motion->max_translation_change_depth_ratio =
        options_.sandwich_max_translation_change_depth_ratio;
    sandwich_motion->max_rotation_change_deg = options_.sandwich_max_rotation_change_deg;
  }
  if (mode == Mode::kRelocalize) {
    pose_options.min_num_inliers = static_cast<size_t>(options_.relocalization_min_num_inliers);
    if (options_.bounded_relocalization) {
      estimate = RelocalizeWithinBound(index, camera, *keypoints, pose_options,
                                       gap_prior ? &*gap_prior : nullptr, &attempt);
      if (!estimate) return attempt;
      record.num_correspondences = attempt.correspondences.size();
    }
  }
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  CorrespondencePoints(*model_, *keypoints, attempt.correspondences, &points2D, &points3D);
  const auto plausible = [&](const std::optional<FramePoseEstimate>& pose) {
    if (!pose || !prior) return pose.has_value();
    const MotionCheckResult check = CheckMotion(
        *prior, pose->cam_from_world, sandwich_motion ? *sandwich_motion : options_.motion);
    if (!check.plausible && options_.verify_turns_by_tracking &&
        check.translation_change <= check.translation_bound &&
        TurnSeenByTracking(index, *pose, attempt.matches, pose_options.max_error_px)) {
      VLOG(1) << record.name << ": turned " << check.rotation_change_deg << " of "
              << check.rotation_bound_deg << " deg from the prediction, as tracking shows";
      return true;
    }
    VLOG_IF(1, !check.plausible) << record.name << ": implausible pose (" << pose->num_inliers
                                 << " inliers): moved " << check.translation_change << " of "
                                 << check.translation_bound << ", turned "
                                 << check.rotation_change_deg << " of " << check.rotation_bound_deg
                                 << " deg from the " << prior->num_steps << "-step prediction";
    return check.plausible;
  };
  if (prior) {
    // The correspondences the prediction supports first: with repeated parts
    // round the ring, those of a wrong copy lie far from it; and RANSAC on a
    // mostly-inlier set stops after few trials.
    const std::vector<size_t> near = CorrespondencesNearPrior(
        camera, prior->predicted_cam_from_world, points2D, points3D, options_.prior_gate_radius_px);
    std::vector<Eigen::Vector2d> near2D;
    std::vector<Eigen::Vector3d> near3D;
    for (const size_t i : near) {
      near2D.push_back(points2D[i]);
      near3D.push_back(points3D[i]);
    }
    estimate = EstimateFramePose(camera, near2D, near3D, pose_options);
    if (plausible(estimate)) {
      record.prior_gated = true;
      // Inliers over all correspondences under the gated pose.
      CountInliers(camera, points2D, points3D, pose_options.max_error_px, &*estimate);
      // A gated pose that explains under half of the keypoints with
      // correspondences may be one that wrong matches near a wrong prediction
      // agree on (the camera jumped, or a stretch is blind): it stands only if
      // no pose over all of them has many times its inliers. A wrong copy of
      // a repeated part rarely has; a jump in a photo series has 70 times
      // (Herz-Jesus-P25).
      if (estimate->num_inliers * 2 < CountKeypoints(attempt.correspondences)) {
        const std::optional<FramePoseEstimate> overall =
            EstimateFramePose(camera, points2D, points3D, pose_options);
        if (overall &&
            static_cast<double>(estimate->num_inliers) <
                options_.min_gated_inlier_share * static_cast<double>(overall->num_inliers)) {
          VLOG(1) << record.name << ": the prior-gated pose has " << estimate->num_inliers
                  << " inliers, a pose over all correspondences " << overall->num_inliers;
          estimate.reset();
          if (plausible(overall)) estimate = overall;
          if (!estimate) return attempt;
        }
      }
    } else {
      estimate.reset();
    }
  }
  if (!estimate) {
    // No prior, or the prediction was off: all correspondences, and the
    // motion check still applies. (A bounded relocalisation has its pose.)
    estimate = EstimateFramePose(camera, points2D, points3D, pose_options);
    if (!plausible(estimate)) estimate.reset();
  }
  if (!estimate) return attempt;
  if (options_.min_num_reference_inliers > 0) {
    std::vector<char> trusted(attempt.correspondences.size());
    for (size_t i = 0; i < trusted.size(); ++i) {
      trusted[i] = static_cast<char>(IsReferenceCorrespondence(attempt.correspondences[i]));
    }
    FramePoseEstimate held = *estimate;
    std::optional<Rigid3d> drifted;
    if (options_.held_pose_from_reference_ransac) {
      // Near the pose found: a copy of a repeated part lies far from it, a
      // misplaced anchor's pull a few pixels.
      std::vector<char> near_trusted(trusted.size(), 0);
      for (const size_t i : CorrespondencesNearPrior(camera, estimate->cam_from_world, points2D,
                                                     points3D, options_.prior_gate_radius_px)) {
        near_trusted[i] = trusted[i];
      }
      std::optional<FramePoseEstimate> start = EstimateTrustedPose(
          camera, points2D, points3D, near_trusted,
          static_cast<size_t>(options_.min_num_reference_inliers), pose_options);
      const size_t num_start = start ? CountTrustedInliers(*start, trusted) : 0;
      const size_t num_held = CountTrustedInliers(held, trusted);
      if (num_start > num_held) {
        VLOG(1) << record.name << ": the reference alone gives a pose with " << num_start
                << " reference inliers (against " << num_held << ")";
        if (static_cast<double>(num_held) <=
            options_.drift_max_reference_share * static_cast<double>(num_start)) {
          drifted = estimate->cam_from_world;
        }
        held = std::move(*start);
      }
    }
    std::vector<Eigen::Matrix2d> weights;
    if (options_.weight_by_point_uncertainty) {
      weights = InlierWeights(camera, estimate->cam_from_world, attempt.correspondences, trusted);
    }
    if (RefineOnTrustedInliers(camera, points2D, points3D, trusted,
                               static_cast<size_t>(options_.min_num_reference_inliers),
                               pose_options, &held,
                               options_.weight_by_point_uncertainty ? &weights : nullptr) &&
        held.num_inliers >= pose_options.min_num_inliers && plausible(held)) {
      estimate = std::move(held);
      attempt.drifted_cam_from_world = drifted;
    }
  }
  record.num_inliers = estimate->num_inliers;
  record.mean_reproj_error_px = estimate->mean_reproj_error_px;
  frame.rival_ratio = 0.0;
  if (mode == Mode::kRelocalize) {
    // How clearly the place was chosen: the strongest pose elsewhere (at the
    // acceptance threshold of tracking, not of relocalisation).
    if (const std::optional<PoseHypothesis> rival =
            PlaceRival(camera, *keypoints, options_.pose, attempt.matches, *estimate,
                       attempt.correspondences)) {
      frame.rival_ratio = static_cast<double>(rival->num_inliers) /
                          static_cast<double>(std::max<size_t>(estimate->num_inliers, 1));
      // rival_from_world maps a world point X seen at x = chosen * X to the
      // point the rival pose sees at x.
      frame.rival_from_world = rival->cam_from_world.Inverse() * estimate->cam_from_world;
      VLOG(1) << record.name << ": another place has " << rival->num_inliers << " inliers (chosen "
              << estimate->num_inliers << "), "
              << (ProjectionCenter(rival->cam_from_world) -
                  ProjectionCenter(estimate->cam_from_world))
                     .norm()
              << " away";
    }
  }
  attempt.estimate = std::move(*estimate);
  attempt.success = true;
  return attempt;
}

std::vector<Eigen::Matrix2d> SequentialRegistrar::InlierWeights(
    const Camera& camera, const Rigid3d& cam_from_world,
    const std::vector<Correspondence2D3D>& correspondences, const std::vector<char>& trusted) {
  std::vector<Eigen::Matrix2d> weights(correspondences.size(), Eigen::Matrix2d::Zero());
  for (size_t i = 0; i < correspondences.size(); ++i) {
    const point3D_t point3D_id = correspondences[i].point3D_id;
    const Point3D& point3D = model_->GetPoint3D(point3D_id);
    std::optional<Eigen::Matrix3d> covariance;
    if (trusted[i]) {
      auto it = reference_covariances_.find(point3D_id);
      if (it == reference_covariances_.end()) {
        it = reference_covariances_
                 .emplace(point3D_id, PointCovariance(*model_, point3D, &reference_ids_))
                 .first;
      }
      covariance = it->second;
    } else if (options_.held_pose_uses_video_points) {
      covariance = PointCovariance(*model_, point3D);
    } else {
      continue;
    }
    weights[i] = ReprojectionSqrtInformation(camera, cam_from_world, point3D.xyz, covariance);
  }
  return weights;
}

std::vector<std::vector<const CandidateMatches*>> SequentialRegistrar::GroupByPlace(
    const std::vector<CandidateMatches>& matches, double same_place) const {
  // Greedily, in candidate order (nearest the prediction, then best
  // retrieved), by the distance of their centres to each group's first.
  std::vector<std::vector<const CandidateMatches*>> places;
  std::vector<Eigen::Vector3d> place_centers;
  for (const CandidateMatches& candidate : matches) {
    const Eigen::Vector3d center =
        ProjectionCenter(model_->GetImage(candidate.image_id).cam_from_world);
    size_t p = 0;
    while (p < places.size() && (place_centers[p] - center).norm() > same_place) ++p;
    if (p == places.size()) {
      places.emplace_back();
      place_centers.push_back(center);
    }
    places[p].push_back(&candidate);
  }
  return places;
}

std::vector<Correspondence2D3D> SequentialRegistrar::PlaceCorrespondences(
    const std::vector<const CandidateMatches*>& place) const {
  CorrespondenceCollector collector;
  for (const CandidateMatches* candidate : place) {
    collector.AddMatches(*model_, candidate->image_id, candidate->matches, true,
                         MaxProposedPoint3DId(candidate->image_id));
  }
  return collector.Resolve(static_cast<size_t>(options_.max_correspondences_per_keypoint));
}

std::optional<PoseHypothesis> SequentialRegistrar::PlaceRival(
    const Camera& camera, const KeypointPositionList& keypoints,
    const FramePoseOptions& pose_options, const std::vector<CandidateMatches>& matches,
    const FramePoseEstimate& chosen,
    const std::vector<Correspondence2D3D>& chosen_correspondences) const {
  const double depth = MedianInlierDepth(*model_, chosen, chosen_correspondences);
  if (depth <= 0.0) return std::nullopt;
  const double same_place = options_.relocalization_bound.same_place_depth_ratio * depth;
  const Eigen::Vector3d chosen_center = ProjectionCenter(chosen.cam_from_world);
  std::optional<PoseHypothesis> rival;
  for (const std::vector<const CandidateMatches*>& place : GroupByPlace(matches, same_place)) {
    const std::vector<Correspondence2D3D> correspondences = PlaceCorrespondences(place);
    std::vector<Eigen::Vector2d> place2D;
    std::vector<Eigen::Vector3d> place3D;
    CorrespondencePoints(*model_, keypoints, correspondences, &place2D, &place3D);
    if (place2D.size() < pose_options.min_num_inliers) continue;
    const std::optional<FramePoseEstimate> estimate =
        EstimateFramePose(camera, place2D, place3D, pose_options);
    if (!estimate ||
        (ProjectionCenter(estimate->cam_from_world) - chosen_center).norm() <= same_place) {
      continue;
    }
    if (!rival || estimate->num_inliers > rival->num_inliers) {
      rival = PoseHypothesis{estimate->cam_from_world, estimate->num_inliers};
    }
  }
  return rival;
}

std::optional<FramePoseEstimate> SequentialRegistrar::RelocalizeWithinBound(
    size_t index, const Camera& camera, const KeypointPositionList& keypoints,
    const FramePoseOptions& pose_options, const MotionPrior* gap_prior, Attempt* attempt) {
  const FrameRecord& record = state_.frames[index].record;
  // A pose hypothesis from the matches of some candidates.
  struct Hypothesis {
    FramePoseEstimate estimate;
    std::vector<Correspondence2D3D> correspondences;
  };
  std::vector<Hypothesis> hypotheses;
  const auto estimate_from = [&](std::vector<Correspondence2D3D> correspondences) {
    std::vector<Eigen::Vector2d> points2D;
    std::vector<Eigen::Vector3d> points3D;
    CorrespondencePoints(*model_, keypoints, correspondences, &points2D, &points3D);
    if (points2D.size() < pose_options.min_num_inliers) return;
    std::optional<FramePoseEstimate> estimate =
        EstimateFramePose(camera, points2D, points3D, pose_options);
    if (!estimate) return;
    hypotheses.push_back({std::move(*estimate), std::move(correspondences)});
  };
  // Over all candidates: the frame's correspondences as EstimatePose
  // collected them (a relocalisation has no temporal candidates).
  estimate_from(attempt->correspondences);
  if (gap_prior == nullptr) {
    if (hypotheses.empty()) return std::nullopt;
    attempt->correspondences = std::move(hypotheses[0].correspondences);
    return std::move(hypotheses[0].estimate);
  }
  const std::vector<std::vector<const CandidateMatches*>> places =
      GroupByPlace(attempt->matches,
                   options_.relocalization_bound.same_place_depth_ratio * gap_prior->scene_depth);
  if (places.size() > 1) {
    for (const std::vector<const CandidateMatches*>& place : places) {
      estimate_from(PlaceCorrespondences(place));
    }
  }
  std::vector<PoseHypothesis> poses;
  for (const Hypothesis& hypothesis : hypotheses) {
    poses.push_back({hypothesis.estimate.cam_from_world, hypothesis.estimate.num_inliers});
  }
  const RelocalizationChoice choice =
      ChooseRelocalization(*gap_prior, poses, options_.relocalization_bound);
  VLOG(1) << record.name << ": relocalisation " << RelocalizationDecisionName(choice.decision)
          << " (" << places.size() << " places, " << poses.size() << " poses, radius "
          << choice.radius << ", " << gap_prior->num_steps << " frames on; best inside "
          << (choice.best_inside ? poses[*choice.best_inside].num_inliers : 0) << " inliers, rival "
          << (choice.rival ? poses[*choice.rival].num_inliers : 0) << ")";
  if (!choice.chosen) return std::nullopt;
  Hypothesis& chosen = hypotheses[*choice.chosen];
  attempt->correspondences = std::move(chosen.correspondences);
  return std::move(chosen.estimate);
}

void SequentialRegistrar::Triangulate(size_t index, Attempt* attempt) {
  const image_t frame_id = images_[index].image_id;
  const Image& frame = model_->GetImage(frame_id);
  const Camera& camera = model_->GetCamera(frame.camera_id);
  std::vector<TriangulationPartner> partners;
  // Computed pairs only make up for temporal partners the database lacks.
  int num_computed = 0;
  for (const CandidateMatches& candidate : attempt->matches) {
    num_computed +=
        candidate.kind == CandidateKind::kTemporal && candidate.source == MatchSource::kDatabase
            ? 1
            : 0;
  }
  for (CandidateMatches& candidate : attempt->matches) {
    // Reference images join with their database matches, spatial candidates
    // only: they are near the predicted pose, where a retrieval candidate may
    // show a repeated part elsewhere.
    const bool reference = options_.triangulate_with_reference &&
                           candidate.kind == CandidateKind::kSpatial &&
                           candidate.source == MatchSource::kDatabase;
    if (candidate.kind != CandidateKind::kTemporal && !reference) continue;
    TriangulationPartner partner;
    partner.image_id = candidate.image_id;
    partner.may_link_existing = !reference;
    if (candidate.source == MatchSource::kDatabase ||
        num_computed >= options_.max_num_computed_triangulation_pairs) {
      partner.matches = candidate.matches;
    } else {
      // Guided 2D-3D matches cover only keypoints with points; new points
      // need all keypoints, matched along the epipolar lines of the poses.
      const Image& other = model_->GetImage(candidate.image_id);
      partner.matches =
          MatchEpipolarGuided(camera, frame.cam_from_world, *features_.Keypoints(frame_id),
                              *features_.Descriptors(frame_id), model_->GetCamera(other.camera_id),
                              other.cam_from_world, *features_.Keypoints(other.image_id),
                              *features_.Descriptors(other.image_id), options_.matching.guided);
      candidate.matches = partner.matches;
      ++num_computed;
    }
    partners.push_back(std::move(partner));
  }
  TriangulateFrame(model_, frame_id, partners, options_.triangulation);
}

void SequentialRegistrar::RecordComputedMatches(size_t index,
                                                const std::vector<CandidateMatches>& matches) {
  const image_t frame_id = images_[index].image_id;
  const Image& frame = model_->GetImage(frame_id);
  for (const CandidateMatches& candidate : matches) {
    if (candidate.source == MatchSource::kDatabase) continue;
    const Image& other = model_->GetImage(candidate.image_id);
    std::vector<FeatureMatch> verified = FilterMatchesByEpipolarError(
        model_->GetCamera(frame.camera_id), frame.cam_from_world, *features_.Keypoints(frame_id),
        model_->GetCamera(other.camera_id), other.cam_from_world,
        *features_.Keypoints(other.image_id), candidate.matches,
        options_.matching.guided.max_epipolar_error);
    if (verified.size() < options_.matching.min_num_matches) continue;
    summary_.computed_matches[{frame_id, candidate.image_id}] = std::move(verified);
  }
}

}  // namespace anchorloc::internal
