// The motion prior of sequential registration: a constant-velocity
// prediction of the next pose and the check that an estimated pose is a
// plausible motion from it. In a scene of repeated parts (a ring of identical
// swirlers) a pose at a wrong copy fits the features just as well; only its
// distance from the prediction gives it away.
#pragma once

#include <optional>
#include <vector>

#include "geometry/rigid3.h"

namespace anchorloc {

// Angle in degrees of the rotation between two poses' orientations.
double RotationDifferenceDeg(const Rigid3d& a, const Rigid3d& b);

// Distance between the projection centres of two poses.
double CenterDistance(const Rigid3d& a, const Rigid3d& b);

// Pose moved on from `last` by `fraction` times the motion from `previous` to
// `last` (centre extrapolated linearly, rotation by the relative rotation's
// angle scaled by `fraction`): fraction 1 is the constant-velocity prediction
// one step ahead when the two were one step apart, 0 returns `last`.
Rigid3d ExtrapolatePose(const Rigid3d& previous, const Rigid3d& last, double fraction);

// The pose a fraction t in [0, 1] of the way from `a` to `b` (linear centre,
// slerp rotation).
Rigid3d InterpolatePose(const Rigid3d& a, const Rigid3d& b, double t);

// Median motion of one step between consecutive poses of a sequence: centre
// distance (model units) and rotation (degrees); zeros for fewer than two.
struct MotionStep {
  double distance = 0.0;
  double rotation_deg = 0.0;
};
MotionStep MedianStep(const std::vector<Rigid3d>& poses_in_order);

// The prior of one frame.
struct MotionPrior {
  Rigid3d predicted_cam_from_world;
  // Recent speed per frame step: centre distance (model units) and rotation
  // (degrees); 0 if only one registered frame is known.
  double speed = 0.0;
  double angular_speed_deg = 0.0;
  // Frame steps from the last registered frame to this one (>= 1).
  double num_steps = 1.0;
  // Median depth of the last registered frame's 3D points (model units);
  // the scale of the translation floor.
  double scene_depth = 0.0;
};

// Bounds on the change from the prediction.
struct MotionCheckOptions {
  // Rotation allowed beyond the prediction, degrees, plus
  // rotation_speed_factor times the recent rotation per step times the steps.
  double max_rotation_change_deg = 10.0;
  double rotation_speed_factor = 3.0;
  // Translation allowed, as a fraction of the scene depth, plus
  // translation_speed_factor times the recent speed times the steps.
  double max_translation_change_depth_ratio = 0.25;
  double translation_speed_factor = 3.0;
  // Caps on the bounds however long the gap: a repeated part one period away
  // (18 degrees round a ring of 20) must stay outside them. A cap never falls
  // below its speed factor times the recent motion of one step: sparsely
  // sampled frames (every 10th of a video, a photo series) move further a
  // step than any floor, and constant velocity predicts uneven steps badly.
  double rotation_bound_cap_deg = 12.0;
  double translation_bound_cap_depth_ratio = 0.6;

  // True if every bound is non-negative, the depth ratio positive and each
  // cap at least its floor.
  bool Check() const;
};

// What CheckMotion measured and decided.
struct MotionCheckResult {
  bool plausible = false;
  double translation_change = 0.0;  // model units
  double rotation_change_deg = 0.0;
  double translation_bound = 0.0;
  double rotation_bound_deg = 0.0;
};

// Whether `estimated` is a plausible motion from the prior's prediction:
// both the centre distance and the rotation change within their bounds.
MotionCheckResult CheckMotion(const MotionPrior& prior, const Rigid3d& estimated,
                              const MotionCheckOptions& options);

// Whether a piece of frames placed inside a gap moves against both of its
// sides: each side's pose lies beyond the translation bound of its prior from
// the piece (predicted from the piece's end next to it, with the piece's
// velocity there). On translation alone: a copy along a pipe or round a ring
// is displaced, while a short piece's turn rate, extrapolated over a gap,
// says little.
bool PieceContradictsBothSides(const MotionPrior& before_from_piece, const Rigid3d& before,
                               const MotionPrior& after_from_piece, const Rigid3d& after,
                               const MotionCheckOptions& options);

// Relocalisation after a gap: the probe cannot be anywhere. Its centre lies
// within a radius of the constant-velocity prediction from before the gap,
// and its orientation within an angle of it, both growing with the frames
// elapsed. Among pose hypotheses at different places (one per candidate
// place, say), one is taken only if it lies within those bounds and clearly
// beats every other.
struct RelocalizationBoundOptions {
  // Radius: floor_depth_ratio times the scene depth plus speed_factor times
  // the recent speed times the frames elapsed (the probe may have sped up to
  // 1 + speed_factor times its pace, or stopped).
  double floor_depth_ratio = 0.5;
  double speed_factor = 1.0;
  // Rotation from the prediction allowed: rotation_floor_deg plus
  // speed_factor times the recent rotation per frame times the frames.
  double rotation_floor_deg = 30.0;
  // Hypotheses whose centres are closer than this fraction of the scene
  // depth are one place (the one with more inliers stands for it).
  double same_place_depth_ratio = 0.5;
  // The chosen place needs this many times the inliers of any other place
  // within the radius, and at least as many as any place outside it (a
  // stronger place outside says the prediction, not the place, is wrong).
  double min_inlier_ratio = 1.5;

  bool Check() const;
};

struct PoseHypothesis {
  Rigid3d cam_from_world;
  size_t num_inliers = 0;
};

// Why a hypothesis was taken or none.
enum class RelocalizationDecision {
  kChosen,
  kNoHypothesis,
  kOutsideBound,  // no hypothesis within the radius
  kAmbiguous,     // another place is (nearly) as strong
};
const char* RelocalizationDecisionName(RelocalizationDecision decision);

struct RelocalizationChoice {
  RelocalizationDecision decision = RelocalizationDecision::kNoHypothesis;
  std::optional<size_t> chosen;  // index into the hypotheses, with kChosen
  double radius = 0.0;           // model units
  double rotation_bound_deg = 0.0;
  // The best place within the radius and the strongest other place (index
  // into the hypotheses, if any), as measured.
  std::optional<size_t> best_inside;
  std::optional<size_t> rival;
};

// The motion-bounded test of `hypotheses` against `gap_prior` (prediction
// from the last registered frame before the gap, num_steps the frames since).
RelocalizationChoice ChooseRelocalization(const MotionPrior& gap_prior,
                                          const std::vector<PoseHypothesis>& hypotheses,
                                          const RelocalizationBoundOptions& options);

// The confidence (0 to 1) in a registered frame's place: its pose support
// times the certainty of its track's place. Support: num_inliers over twice
// min_num_inliers (0.5 at the acceptance threshold), at most 1; 1 for an
// anchor (anchor_register verified it). Certainty: 1 on a trusted track; on an
// unconfirmed one, half of one minus rival_ratio, the inliers of the strongest
// other place its first frame found over its own (at most 0.5: no anchor
// confirmed the place; 0 where another place is as strong).
double PlaceConfidence(size_t num_inliers, size_t min_num_inliers, bool anchor, bool trusted,
                       double rival_ratio);

}  // namespace anchorloc
