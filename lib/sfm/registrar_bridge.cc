// Bridging a gap of tracking (issue #16): a floating piece placed from a
// side, or a turn on the spot chained by rotations.
#include <algorithm>

#include <glog/logging.h>

#include "estimators/pure_rotation.h"
#include "sfm/correspondences.h"
#include "sfm/floating_piece.h"
#include "sfm/motion_model.h"
#include "sfm/registrar.h"
#include "sfm/registration_common.h"
#include "util/timer.h"

namespace anchorloc::internal {
namespace {

std::vector<FeatureMatch> InlierMatches(const Database& database, image_t image_id1,
                                        image_t image_id2) {
  return FromMatchMatrix(database.ReadTwoViewGeometry(image_id1, image_id2).inlier_matches);
}

}  // namespace

std::vector<Correspondence2D3D> SequentialRegistrar::PooledCorrespondences(size_t index) const {
  const image_t image_id = images_[index].image_id;
  CorrespondenceCollector collector;
  for (const PairPartner& partner : pairs_.Partners(image_id)) {
    const bool reference = reference_ids_.count(partner.image_id) > 0;
    if (!reference &&
        !(options_.bridge_through_trusted_frames && OnTrustedTrack(partner.image_id))) {
      continue;
    }
    collector.AddMatches(*model_, partner.image_id,
                         InlierMatches(database_, image_id, partner.image_id), reference,
                         MaxProposedPoint3DId(partner.image_id));
  }
  return collector.Resolve(static_cast<size_t>(options_.max_correspondences_per_keypoint));
}

SequentialRegistrar::Attempt SequentialRegistrar::AttemptAtPose(
    size_t index, const Rigid3d& cam_from_world, std::vector<Correspondence2D3D> correspondences) {
  Attempt attempt;
  attempt.estimate.cam_from_world = cam_from_world;
  attempt.correspondences = std::move(correspondences);
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  CorrespondencePoints(*model_, *features_.Keypoints(images_[index].image_id),
                       attempt.correspondences, &points2D, &points3D);
  CountInliers(model_->GetCamera(images_[index].camera_id), points2D, points3D,
               options_.pose.max_error_px, &attempt.estimate);
  return attempt;
}

void SequentialRegistrar::CommitBridged(size_t index, long root, bool held, Attempt* attempt) {
  FrameState& frame = state_.frames[index];
  // Before Commit: a local adjustment it runs must keep a held frame.
  frame.held = held;
  Commit(index, attempt);
  frame.track_root = root;
  frame.record.registered = true;
  frame.record.method = RegistrationMethod::kBridged;
  frame.record.prior_gated = false;
  frame.record.num_correspondences = attempt->correspondences.size();
  frame.record.num_inliers = attempt->estimate.num_inliers;
  frame.record.mean_reproj_error_px = attempt->estimate.mean_reproj_error_px;
}

bool SequentialRegistrar::OnTrustedTrack(image_t image_id) const {
  const auto it = frame_of_image_.find(image_id);
  if (it == frame_of_image_.end()) return false;
  const FrameState& frame = state_.frames[it->second];
  return frame.registered && Trusted(frame.track_root);
}

std::vector<size_t> SequentialRegistrar::FailedRun(long start, int step, size_t max_frames) const {
  std::vector<size_t> run;
  for (long j = start; j >= 0 && j < static_cast<long>(state_.frames.size()) &&
                       run.size() < max_frames && !state_.frames[static_cast<size_t>(j)].registered;
       j += step) {
    run.push_back(static_cast<size_t>(j));
  }
  return run;
}

std::optional<SequentialRegistrar::PieceTrial> SequentialRegistrar::BuildPieceTrial(
    std::vector<size_t> members, const std::string& context,
    std::vector<std::vector<Correspondence2D3D>> pooled) {
  PieceTrial trial;
  trial.members = std::move(members);
  trial.frames.resize(trial.members.size());
  for (size_t m = 0; m < trial.members.size(); ++m) {
    const DatabaseImage& image = images_[trial.members[m]];
    AddCameraIfMissing(database_, image.camera_id, model_,
                       options_.intrinsics_from_reference ? &reference_list_ : nullptr);
    trial.frames[m].camera = &model_->GetCamera(image.camera_id);
    trial.frames[m].keypoints = *features_.Keypoints(image.image_id);
  }
  // Matches with the next two frames: longer spans merge the few, blurred
  // tracks of a weak stretch into inconsistent ones. At most
  // bridge_max_matches_per_pair of a pair, spread over its matches: a piece
  // of well-textured frames (a jump in a photo series) needs no more to be
  // placed, or refused.
  std::vector<PieceMatches> matches;
  const size_t max_matches = static_cast<size_t>(options_.bridge_max_matches_per_pair);
  for (size_t a = 0; a < trial.members.size(); ++a) {
    for (size_t b = a + 1; b < std::min(trial.members.size(), a + 3); ++b) {
      const image_t id_a = images_[trial.members[a]].image_id;
      const image_t id_b = images_[trial.members[b]].image_id;
      if (!pairs_.HasPair(id_a, id_b)) continue;
      std::vector<FeatureMatch> pair_matches = InlierMatches(database_, id_a, id_b);
      if (pair_matches.size() > max_matches) {
        std::vector<FeatureMatch> spread(max_matches);
        for (size_t k = 0; k < max_matches; ++k) {
          spread[k] = pair_matches[k * pair_matches.size() / max_matches];
        }
        pair_matches = std::move(spread);
      }
      matches.push_back({a, b, std::move(pair_matches)});
    }
  }
  Timer timer;
  std::optional<FloatingPiece> piece =
      BuildFloatingPiece(trial.frames, matches, options_.bridge_piece);
  const double build_ms = timer.ElapsedMilliseconds();
  const std::string& name = state_.frames[trial.members.back()].record.name;
  if (!piece || piece->num_frames < static_cast<size_t>(options_.bridge_min_frames)) {
    VLOG(1) << name << ": no piece of the " << trial.members.size() << " failed frames " << context
            << " (" << (piece ? piece->num_frames : 0) << " joined)";
    return std::nullopt;
  }
  trial.piece = std::move(*piece);

  // Correspondences through every verified pair with a reference image (the
  // failed attempts' candidates were a prediction's few) and, if
  // bridge_through_trusted_frames, with a registered frame of a trusted
  // track: the frames beside the gap, whose points hold the true place.
  trial.frame_correspondences.resize(trial.members.size());
  for (size_t m = 0; m < trial.members.size(); ++m) {
    if (!trial.piece.cams_from_piece[m]) continue;
    trial.frame_correspondences[m] =
        pooled.empty() ? PooledCorrespondences(trial.members[m]) : std::move(pooled[m]);
    for (const Correspondence2D3D& c : trial.frame_correspondences[m]) {
      trial.correspondences.push_back({m, c.point2D_idx, model_->GetPoint3D(c.point3D_id).xyz});
    }
  }
  timer.Restart();
  std::optional<PiecePlacement> placement =
      PlacePiece(trial.piece, trial.frames, trial.correspondences, options_.bridge_placement);
  VLOG(1) << name << ": piece of " << trial.piece.num_frames << " frames built in " << build_ms
          << " ms, placed in " << timer.ElapsedMilliseconds() << " ms";
  if (!placement) {
    VLOG(1) << name << ": a piece of " << trial.piece.num_frames << " frames not placed ("
            << trial.correspondences.size() << " reference correspondences)";
    return std::nullopt;
  }
  trial.placement = std::move(*placement);
  trial.first = static_cast<size_t>(
      std::find_if(trial.piece.cams_from_piece.begin(), trial.piece.cams_from_piece.end(),
                   [](const std::optional<Rigid3d>& pose) { return pose.has_value(); }) -
      trial.piece.cams_from_piece.begin());
  // The piece's median depth at its first frame (world units).
  std::vector<double> depths;
  for (const Eigen::Vector3d& point : trial.piece.points) {
    const double z =
        (*trial.placement.cams_from_world[trial.first] * (trial.placement.world_from_piece * point))
            .z();
    if (z > 0) depths.push_back(z);
  }
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  trial.depth = depths.empty() ? 0.0 : depths[depths.size() / 2];
  return trial;
}

std::optional<PiecePlacement> SequentialRegistrar::PlacePieceWithout(
    const PieceTrial& trial, const std::vector<char>& used) const {
  std::vector<PieceWorldCorrespondence> others;
  std::vector<size_t> others_index;
  for (size_t i = 0; i < trial.correspondences.size(); ++i) {
    if (used[i]) continue;
    others.push_back(trial.correspondences[i]);
    others_index.push_back(i);
  }
  PiecePlacementOptions rival_options = options_.bridge_placement;
  rival_options.min_num_inliers = std::max<size_t>(
      3, static_cast<size_t>(static_cast<double>(trial.placement.num_inliers) /
                             options_.relocalization_bound.min_inlier_ratio / 2.0));
  std::optional<PiecePlacement> other =
      PlacePiece(trial.piece, trial.frames, others, rival_options);
  if (other) {
    // Its mask over all correspondences.
    std::vector<char> mask(trial.correspondences.size(), 0);
    for (size_t k = 0; k < others.size(); ++k) mask[others_index[k]] = other->inlier_mask[k];
    other->inlier_mask = std::move(mask);
  }
  return other;
}

bool SequentialRegistrar::PlacesApart(const PieceTrial& trial,
                                      const std::optional<PiecePlacement>& a,
                                      const std::optional<PiecePlacement>& b) const {
  return a && b && a->cams_from_world[trial.first] && b->cams_from_world[trial.first] &&
         CenterDistance(*a->cams_from_world[trial.first], *b->cams_from_world[trial.first]) >
             options_.relocalization_bound.same_place_depth_ratio * trial.depth;
}

bool SequentialRegistrar::CommitPiece(PieceTrial* trial, const PiecePlacement& chosen,
                                      const std::optional<PiecePlacement>& rival,
                                      RegistrationMethod method, const std::string& context) {
  const std::vector<size_t>& members = trial->members;
  const bool elsewhere = PlacesApart(*trial, chosen, rival);
  const double rival_ratio =
      elsewhere ? static_cast<double>(rival->num_inliers) / static_cast<double>(chosen.num_inliers)
                : 0.0;
  // Each placed frame's correspondences that reproject under its placed pose
  // are its inliers, linked as a tracked frame's.
  std::vector<std::optional<Attempt>> attempts(members.size());
  size_t last = members.size();  // the farthest frame from the start with support
  for (size_t m = trial->first; m < members.size(); ++m) {
    if (!chosen.cams_from_world[m]) continue;
    const Attempt& attempt = attempts[m].emplace(AttemptAtPose(
        members[m], *chosen.cams_from_world[m], std::move(trial->frame_correspondences[m])));
    if (attempt.estimate.num_inliers >= static_cast<size_t>(options_.bridge_min_end_inliers)) {
      last = m;
    }
  }
  const std::string& name = state_.frames[members.back()].record.name;
  if (last == members.size()) {
    VLOG(1) << name << ": no frame of the piece has " << options_.bridge_min_end_inliers
            << " inliers of its own";
    return false;
  }
  // Registered from the start up to that frame: beyond it the piece's shape
  // is extrapolated, and bends (on the faint dash, 12 and 16 mm off at two
  // frames without a correspondence of their own).
  const long root = static_cast<long>(members[trial->first]);
  for (size_t m = trial->first; m <= last; ++m) {
    if (!attempts[m]) continue;
    CommitBridged(members[m], root, /*held=*/false, &*attempts[m]);
    state_.frames[members[m]].record.method = method;
  }
  FrameState& root_frame = state_.frames[static_cast<size_t>(root)];
  root_frame.rival_ratio = rival_ratio;
  if (elsewhere) {
    root_frame.rival_from_world =
        rival->cams_from_world[trial->first]->Inverse() * *chosen.cams_from_world[trial->first];
  }
  // The piece's points, seen by two or more of its frames where those
  // keypoints have none yet: what tracking continues from after the gap.
  size_t num_points = 0;
  const FloatingPiece& piece = trial->piece;
  for (size_t p = 0; p < piece.points.size(); ++p) {
    std::vector<TrackElement> track;
    for (const auto& [m, point2D_idx] : piece.tracks[p]) {
      const image_t image_id = images_[members[m]].image_id;
      if (!state_.frames[members[m]].registered ||
          model_->GetImage(image_id).points2D[point2D_idx].HasPoint3D()) {
        continue;
      }
      track.push_back({image_id, point2D_idx});
    }
    if (track.size() < 2) continue;
    model_->AddPoint3D(chosen.world_from_piece * piece.points[p], track);
    ++num_points;
  }
  for (const size_t member : members) {
    if (state_.frames[member].registered) {
      state_.frames[member].scene_depth = MedianPointDepth(*model_, images_[member].image_id);
    }
  }
  // A piece that the track before it cannot reach puts that track on trial,
  // as a relocalised frame would.
  if (options_.revise_contradicted_tracks && state_.frames[static_cast<size_t>(root)].registered) {
    ReviseContradictedPieces(static_cast<size_t>(root));
  }
  LOG(INFO) << name << ": " << RegistrationMethodName(method) << " " << last + 1 - trial->first
            << " of the " << members.size() << " failed frames " << context << ", "
            << state_.frames[members[trial->first]].record.name << " to "
            << state_.frames[members[last]].record.name << " (a piece of " << piece.num_frames
            << ")"
            << " (" << chosen.num_inliers << " correspondences"
            << (elsewhere ? ", another place " + std::to_string(rival->num_inliers) : std::string())
            << "; " << num_points << " new points)";
  return true;
}

bool SequentialRegistrar::BridgeGap(size_t side, int outward, size_t max_frames) {
  // The failed frames next to `side`, nearest first.
  std::vector<size_t> members =
      FailedRun(static_cast<long>(side) + outward, outward,
                std::min(max_frames, static_cast<size_t>(options_.bridge_window_frames)));
  if (members.size() < static_cast<size_t>(options_.bridge_min_frames)) return false;
  const std::string& side_name = state_.frames[side].record.name;
  const std::string context = "beside " + side_name;
  std::optional<PieceTrial> trial = BuildPieceTrial(std::move(members), context);
  if (!trial) return false;
  const std::string& name = state_.frames[trial->members.back()].record.name;
  const size_t first = trial->first;
  const size_t num_frames = trial->piece.num_frames;
  // The strongest other place: a placement without the chosen one's inliers;
  // and, should the motion from the side not reach the strongest, a third
  // without the inliers of either (each with at least half the inliers a
  // place needs to count as a rival of the strongest).
  std::optional<PiecePlacement> chosen = trial->placement;
  std::optional<PiecePlacement> rival = PlacePieceWithout(*trial, chosen->inlier_mask);
  // The piece must start at its side: its frame nearest `side` within
  // bridge_max_side_gap frames of it, where the motion from the side reaches
  // (CheckMotion). A copy that the pooled evidence favours lies one part away.
  const double side_gap =
      std::abs(static_cast<double>(trial->members[first]) - static_cast<double>(side));
  if (side_gap > options_.bridge_max_side_gap) {
    VLOG(1) << name << ": a piece of " << num_frames << " frames starts " << side_gap
            << " frames from " << side_name;
    return false;
  }
  const MotionPrior side_prior = PriorFromSide(trial->members[first], side);
  const auto reached = [&](const std::optional<PiecePlacement>& p) {
    return CheckMotion(side_prior, *p->cams_from_world[first], options_.motion);
  };
  const MotionCheckResult check = reached(chosen);
  bool unreachable_rival = false;
  if (!check.plausible && Trusted(state_.frames[side].track_root) &&
      PlacesApart(*trial, chosen, rival) &&
      rival->num_inliers >= options_.bridge_placement.min_num_inliers && reached(rival).plausible) {
    // A side on a trusted track bounds where the piece can start, a frame or
    // two on: the strongest placement beyond that bound is a repeated part
    // (or a wrong piece), and the strongest within it is taken if no third
    // place within it comes close. The one beyond stays its reported rival.
    std::vector<char> used = chosen->inlier_mask;
    for (size_t i = 0; i < used.size(); ++i) used[i] |= rival->inlier_mask[i];
    const std::optional<PiecePlacement> third = PlacePieceWithout(*trial, used);
    if (PlacesApart(*trial, rival, third) && reached(third).plausible &&
        static_cast<double>(third->num_inliers) * options_.relocalization_bound.min_inlier_ratio >
            static_cast<double>(rival->num_inliers)) {
      VLOG(1) << name << ": a piece of " << num_frames << " frames fits two places ("
              << rival->num_inliers << " and " << third->num_inliers
              << " inliers) that the motion from " << side_name << " reaches";
      return false;
    }
    VLOG(1) << name << ": a piece of " << num_frames << " frames placed within the motion "
            << "from " << side_name << " (" << rival->num_inliers << " inliers), not where "
            << chosen->num_inliers << " put it (" << check.translation_change << " of "
            << check.translation_bound << " from the prediction)";
    std::swap(chosen, rival);
    unreachable_rival = true;
  } else if (!check.plausible) {
    VLOG(1) << name << ": a piece of " << num_frames << " frames moved " << check.translation_change
            << " of " << check.translation_bound << ", turned " << check.rotation_change_deg
            << " of " << check.rotation_bound_deg << " deg from " << side_name
            << (PlacesApart(*trial, chosen, rival)
                    ? ", the other place (" + std::to_string(rival->num_inliers) + " of " +
                          std::to_string(chosen->num_inliers) + " inliers) " +
                          std::to_string(CenterDistance(side_prior.predicted_cam_from_world,
                                                        *rival->cams_from_world[first])) +
                          " from the prediction"
                    : std::string());
    return false;
  }
  if (PlacesApart(*trial, chosen, rival) && !unreachable_rival &&
      static_cast<double>(rival->num_inliers) / static_cast<double>(chosen->num_inliers) *
              options_.relocalization_bound.min_inlier_ratio >
          1.0) {
    VLOG(1) << name << ": a piece of " << num_frames << " frames fits two places ("
            << chosen->num_inliers << " and " << rival->num_inliers << " inliers)";
    return false;
  }
  return CommitPiece(&*trial, *chosen, rival, RegistrationMethod::kBridged, context);
}

bool SequentialRegistrar::RelocalizePiece(size_t index) {
  // The failed frames up to `index`, it first, walking back.
  const size_t window = static_cast<size_t>(options_.bridge_window_frames);
  std::vector<size_t> members = FailedRun(static_cast<long>(index), -direction_, window);
  if (members.size() < window) return false;
  // The motion before the gap bounds where the piece can be: from the last
  // registered frame before it, however far.
  const std::optional<size_t> side =
      NearestRegistered(members.back(), -direction_, static_cast<int>(state_.frames.size()));
  if (!side) return false;
  // Within bridge_window_frames of a trusted track, a piece is bridged from
  // it (BridgeGap: within bridge_max_side_gap frames, where its motion
  // reaches) or not at all. Its translation bound is capped at a share of the
  // scene depth, which a copy can lie within (the faint dash of the seed-2
  // render: a piece 4 frames on, on a copy 38 mm from the prediction, within
  // it); a stale prediction (farther on) is what a piece in a gap is for.
  if (Trusted(state_.frames[*side].track_root) &&
      std::abs(static_cast<double>(members.back()) - static_cast<double>(*side)) <=
          options_.bridge_window_frames) {
    return false;
  }
  // Cheap before a piece is built: its frames' correspondences must add up to
  // a relocalisation's inliers.
  std::vector<std::vector<Correspondence2D3D>> pooled;
  size_t num_pooled = 0;
  for (const size_t member : members) {
    pooled.push_back(PooledCorrespondences(member));
    num_pooled += pooled.back().size();
  }
  if (num_pooled < static_cast<size_t>(options_.relocalization_min_num_inliers)) return false;
  const std::string context = "in the gap after " + state_.frames[*side].record.name;
  std::optional<PieceTrial> trial = BuildPieceTrial(std::move(members), context, std::move(pooled));
  if (!trial) return false;
  const std::string& name = state_.frames[index].record.name;
  if (trial->placement.num_inliers < static_cast<size_t>(options_.relocalization_min_num_inliers)) {
    VLOG(1) << name << ": a piece of " << trial->piece.num_frames << " frames has "
            << trial->placement.num_inliers << " inliers, a relocalisation needs "
            << options_.relocalization_min_num_inliers;
    return false;
  }
  const std::optional<PiecePlacement> rival =
      PlacePieceWithout(*trial, trial->placement.inlier_mask);
  // Both places judged at the piece's frame nearest the gap's side; the
  // prior's speed at least the reference's step, as the probe may have set
  // off during the gap.
  size_t near_side = trial->first;
  for (size_t m = trial->first; m < trial->members.size(); ++m) {
    if (trial->placement.cams_from_world[m]) near_side = m;
  }
  const MotionPrior side_prior = PriorFromSide(trial->members[near_side], *side);
  MotionPrior gap_prior = side_prior;
  gap_prior.speed = std::max(gap_prior.speed, reference_step_.distance);
  gap_prior.angular_speed_deg = std::max(gap_prior.angular_speed_deg, reference_step_.rotation_deg);
  std::vector<PoseHypothesis> hypotheses = {
      {*trial->placement.cams_from_world[near_side], trial->placement.num_inliers}};
  if (rival && rival->cams_from_world[near_side]) {
    hypotheses.push_back({*rival->cams_from_world[near_side], rival->num_inliers});
  }
  const RelocalizationChoice choice =
      ChooseRelocalization(gap_prior, hypotheses, options_.relocalization_bound);
  VLOG(1) << name << ": a piece of " << trial->piece.num_frames << " frames "
          << RelocalizationDecisionName(choice.decision) << " (" << trial->placement.num_inliers
          << " inliers, rival " << (rival ? rival->num_inliers : 0) << "; radius " << choice.radius
          << ", " << gap_prior.num_steps << " frames after " << state_.frames[*side].record.name
          << ", "
          << CenterDistance(gap_prior.predicted_cam_from_world, hypotheses[0].cam_from_world)
          << " from its prediction"
          << (hypotheses.size() > 1 ? ", the rival " + std::to_string(CenterDistance(
                                                           gap_prior.predicted_cam_from_world,
                                                           hypotheses[1].cam_from_world))
                                    : std::string())
          << ")";
  if (choice.decision != RelocalizationDecision::kChosen || choice.chosen != size_t{0}) {
    return false;
  }
  // A trusted side keeps its own translation bound, whose cap keeps a
  // repeated part out however long the gap: the looser relocalisation bound
  // is for a place that only an unconfirmed track predicts. (Not its
  // rotation bound: a probe may turn round in a gap, and a copy is displaced.)
  if (Trusted(state_.frames[*side].track_root)) {
    const MotionCheckResult check =
        CheckMotion(side_prior, hypotheses[0].cam_from_world, options_.motion);
    if (check.translation_change > check.translation_bound) {
      VLOG(1) << name << ": a piece of " << trial->piece.num_frames << " frames lies "
              << check.translation_change << " (at most " << check.translation_bound
              << ") from where the trusted " << state_.frames[*side].record.name << " predicts it";
      return false;
    }
  }
  return CommitPiece(&*trial, trial->placement, rival, RegistrationMethod::kRelocalized, context);
}

bool SequentialRegistrar::BridgeTurn(size_t side, int outward, size_t max_frames) {
  const long first = static_cast<long>(side) + outward;
  if (first < 0 || first >= static_cast<long>(state_.frames.size()) ||
      state_.frames[static_cast<size_t>(first)].registered) {
    return false;
  }
  // Only from a side that was about still: a look round on the spot. Its
  // speed over the farthest registered frame behind it within
  // max_velocity_gap frames (a step of 0.2 mm between poses 0.5 mm off
  // looks like 1 mm), else the prior's.
  const MotionPrior prior = PriorFromSide(static_cast<size_t>(first), side);
  double speed = prior.speed;
  for (int d = options_.max_velocity_gap; d >= 2; --d) {
    const long back = static_cast<long>(side) - outward * d;
    if (back < 0 || back >= static_cast<long>(state_.frames.size()) ||
        !state_.frames[static_cast<size_t>(back)].registered) {
      continue;
    }
    speed = CenterDistance(Pose(side), Pose(static_cast<size_t>(back))) / d;
    break;
  }
  if (speed > options_.turn_max_speed_depth_ratio * prior.scene_depth) {
    VLOG(2) << state_.frames[side].record.name << ": no turn on the spot (speed " << speed
            << ", depth " << prior.scene_depth << ")";
    return false;
  }
  const Eigen::Vector3d center = ProjectionCenter(Pose(side));
  const size_t window = std::min(max_frames, static_cast<size_t>(options_.bridge_window_frames));

  // Each frame's rotation from its matches with one of the last two frames
  // of the chain or the side, the centre held at the side's. A frame with no
  // rotation is passed over (it stays failed), two in a row end the chain.
  std::vector<std::pair<size_t, Rigid3d>> chain;
  int num_passed = 0;
  for (long j = first; j >= 0 && j < static_cast<long>(state_.frames.size()) &&
                       j != first + outward * static_cast<long>(window) &&
                       !state_.frames[static_cast<size_t>(j)].registered && num_passed < 2;
       j += outward) {
    const size_t index = static_cast<size_t>(j);
    const DatabaseImage& image = images_[index];
    AddCameraIfMissing(database_, image.camera_id, model_,
                       options_.intrinsics_from_reference ? &reference_list_ : nullptr);
    const Camera& camera = model_->GetCamera(image.camera_id);
    const std::shared_ptr<const KeypointPositionList> keypoints =
        features_.Keypoints(image.image_id);
    std::vector<std::pair<size_t, Rigid3d>> bases;
    for (auto it = chain.rbegin(); it != chain.rend() && bases.size() < 2; ++it) {
      bases.push_back(*it);
    }
    bases.push_back({side, Pose(side)});
    std::optional<Rigid3d> pose;
    for (const auto& [base, base_pose] : bases) {
      const image_t base_id = images_[base].image_id;
      if (!pairs_.HasPair(base_id, image.image_id)) continue;
      const std::shared_ptr<const KeypointPositionList> base_keypoints =
          features_.Keypoints(base_id);
      std::vector<Eigen::Vector2d> points1, points2;
      for (const FeatureMatch& match : InlierMatches(database_, base_id, image.image_id)) {
        points1.push_back((*base_keypoints)[match.point2D_idx1]);
        points2.push_back((*keypoints)[match.point2D_idx2]);
      }
      const std::optional<PureRotationResult> turn =
          EstimatePureRotation(options_.turn_rotation, model_->GetCamera(images_[base].camera_id),
                               camera, points1, points2);
      if (!turn) continue;
      const Eigen::Matrix3d rotation = turn->cam2_from_cam1 * base_pose.rotation.toRotationMatrix();
      pose = Rigid3d(Eigen::Quaterniond(rotation), -rotation * center);
      break;
    }
    if (!pose) {
      ++num_passed;
      continue;
    }
    num_passed = 0;
    chain.push_back({index, *pose});
  }
  // Registered in order on the side's track (a turn cannot move the place),
  // each frame's pooled correspondences (through the frames before it too)
  // that reproject linked. Its correspondences say whether the centre
  // stayed: where turn_min_correspondences of them fit the held pose worse
  // than turn_max_mean_error_px on average, the probe has set off and the
  // chain ends there. (Not the share that fits: a keypoint keeps several
  // candidate points, the wrong ones among repeated parts.)
  const long root = state_.frames[side].track_root;
  size_t num_registered = 0;
  for (const auto& [index, pose] : chain) {
    Attempt attempt = AttemptAtPose(index, pose, PooledCorrespondences(index));
    if (attempt.correspondences.size() >= static_cast<size_t>(options_.turn_min_correspondences) &&
        attempt.estimate.mean_reproj_error_px > options_.turn_max_mean_error_px) {
      VLOG(1) << state_.frames[index].record.name << ": the turn on the spot at "
              << state_.frames[side].record.name << " ends (" << attempt.estimate.num_inliers
              << " of " << attempt.correspondences.size() << " correspondences fit, "
              << attempt.estimate.mean_reproj_error_px << " px)";
      break;
    }
    CommitBridged(index, root, /*held=*/true, &attempt);
    // A turned frame that links no point keeps the side's scene depth (the
    // scale of its motion bounds, and of a turn chained from it).
    FrameState& frame = state_.frames[index];
    if (frame.scene_depth <= 0.0) frame.scene_depth = state_.frames[side].scene_depth;
    ++num_registered;
  }
  if (num_registered < static_cast<size_t>(options_.turn_min_frames)) {
    VLOG(1) << state_.frames[side].record.name << ": a turn of " << num_registered << " of "
            << chain.size() << " frames on the spot (speed " << speed << ", depth "
            << prior.scene_depth << ")";
    for (size_t k = 0; k < num_registered; ++k) Deregister(chain[k].first);
    return false;
  }
  LOG(INFO) << state_.frames[chain[num_registered - 1].first].record.name << ": bridged "
            << num_registered << " frames turning on the spot at "
            << state_.frames[side].record.name;
  return true;
}

}  // namespace anchorloc::internal
