#include "sfm/motion_model.h"
#include "util/option_check.h"

#include <algorithm>
#include <cmath>

namespace anchorloc {

double RotationDifferenceDeg(const Rigid3d& a, const Rigid3d& b) {
  return a.rotation.angularDistance(b.rotation) * 180.0 / M_PI;
}

double CenterDistance(const Rigid3d& a, const Rigid3d& b) {
  return (ProjectionCenter(a) - ProjectionCenter(b)).norm();
}

Rigid3d ExtrapolatePose(const Rigid3d& previous, const Rigid3d& last, double fraction) {
  const Eigen::Vector3d center_previous = ProjectionCenter(previous);
  const Eigen::Vector3d center_last = ProjectionCenter(last);
  const Eigen::Vector3d center = center_last + fraction * (center_last - center_previous);
  // Relative rotation last_from_previous in the camera frame, raised to
  // `fraction` through its angle-axis form (slerp also handles fraction > 1).
  const Eigen::AngleAxisd step(last.rotation * previous.rotation.inverse());
  const Eigen::Quaterniond scaled(Eigen::AngleAxisd(fraction * step.angle(), step.axis()));
  const Eigen::Quaterniond rotation = (scaled * last.rotation).normalized();
  return Rigid3d(rotation, rotation * -center);
}

Rigid3d InterpolatePose(const Rigid3d& a, const Rigid3d& b, double t) {
  return ExtrapolatePose(b, a, -t);
}

bool MotionCheckOptions::Check() const {
  CHECK_OPTION_GE(max_rotation_change_deg, 0);
  CHECK_OPTION_GE(rotation_speed_factor, 0);
  CHECK_OPTION_GT(max_translation_change_depth_ratio, 0);
  CHECK_OPTION_GE(translation_speed_factor, 0);
  CHECK_OPTION_GE(rotation_bound_cap_deg, max_rotation_change_deg);
  CHECK_OPTION_GE(translation_bound_cap_depth_ratio, max_translation_change_depth_ratio);
  return true;
}

MotionStep MedianStep(const std::vector<Rigid3d>& poses_in_order) {
  MotionStep step;
  if (poses_in_order.size() < 2) return step;
  std::vector<double> distances, rotations;
  for (size_t i = 1; i < poses_in_order.size(); ++i) {
    distances.push_back(CenterDistance(poses_in_order[i - 1], poses_in_order[i]));
    rotations.push_back(RotationDifferenceDeg(poses_in_order[i - 1], poses_in_order[i]));
  }
  const auto median = [](std::vector<double>* values) {
    std::nth_element(values->begin(), values->begin() + values->size() / 2, values->end());
    return (*values)[values->size() / 2];
  };
  step.distance = median(&distances);
  step.rotation_deg = median(&rotations);
  return step;
}

bool RelocalizationBoundOptions::Check() const {
  CHECK_OPTION_GT(floor_depth_ratio, 0.0);
  CHECK_OPTION_GE(speed_factor, 0.0);
  CHECK_OPTION_GT(rotation_floor_deg, 0.0);
  CHECK_OPTION_GT(same_place_depth_ratio, 0.0);
  CHECK_OPTION_GE(min_inlier_ratio, 1.0);
  return true;
}

const char* RelocalizationDecisionName(RelocalizationDecision decision) {
  switch (decision) {
    case RelocalizationDecision::kChosen: return "chosen";
    case RelocalizationDecision::kNoHypothesis: return "no_hypothesis";
    case RelocalizationDecision::kOutsideBound: return "outside_bound";
    case RelocalizationDecision::kAmbiguous: return "ambiguous";
  }
  return "unknown";
}

RelocalizationChoice ChooseRelocalization(const MotionPrior& gap_prior,
                                          const std::vector<PoseHypothesis>& hypotheses,
                                          const RelocalizationBoundOptions& options) {
  RelocalizationChoice choice;
  const double steps = std::max(1.0, gap_prior.num_steps);
  choice.radius = options.floor_depth_ratio * gap_prior.scene_depth +
                  options.speed_factor * gap_prior.speed * steps;
  choice.rotation_bound_deg =
      options.rotation_floor_deg + options.speed_factor * gap_prior.angular_speed_deg * steps;
  if (hypotheses.empty()) return choice;
  const Eigen::Vector3d predicted = ProjectionCenter(gap_prior.predicted_cam_from_world);
  const auto inside = [&](size_t i) {
    const Rigid3d& pose = hypotheses[i].cam_from_world;
    return (ProjectionCenter(pose) - predicted).norm() <= choice.radius &&
           RotationDifferenceDeg(pose, gap_prior.predicted_cam_from_world) <=
               choice.rotation_bound_deg;
  };
  for (size_t i = 0; i < hypotheses.size(); ++i) {
    if (inside(i) && (!choice.best_inside ||
                      hypotheses[i].num_inliers > hypotheses[*choice.best_inside].num_inliers)) {
      choice.best_inside = i;
    }
  }
  if (!choice.best_inside) {
    choice.decision = RelocalizationDecision::kOutsideBound;
    return choice;
  }
  const size_t best = *choice.best_inside;
  const Eigen::Vector3d best_center = ProjectionCenter(hypotheses[best].cam_from_world);
  const double same_place = options.same_place_depth_ratio * gap_prior.scene_depth;
  for (size_t i = 0; i < hypotheses.size(); ++i) {
    if ((ProjectionCenter(hypotheses[i].cam_from_world) - best_center).norm() <= same_place) {
      continue;
    }
    if (!choice.rival || hypotheses[i].num_inliers > hypotheses[*choice.rival].num_inliers) {
      choice.rival = i;
    }
  }
  if (choice.rival) {
    const double best_inliers = static_cast<double>(hypotheses[best].num_inliers);
    const double rival_inliers = static_cast<double>(hypotheses[*choice.rival].num_inliers);
    const double needed =
        inside(*choice.rival) ? options.min_inlier_ratio * rival_inliers : rival_inliers;
    if (best_inliers < needed) {
      choice.decision = RelocalizationDecision::kAmbiguous;
      return choice;
    }
  }
  choice.decision = RelocalizationDecision::kChosen;
  choice.chosen = best;
  return choice;
}

MotionCheckResult CheckMotion(const MotionPrior& prior, const Rigid3d& estimated,
                              const MotionCheckOptions& options) {
  MotionCheckResult result;
  const double steps = std::max(1.0, prior.num_steps);
  result.translation_change = CenterDistance(prior.predicted_cam_from_world, estimated);
  result.rotation_change_deg = RotationDifferenceDeg(prior.predicted_cam_from_world, estimated);
  // The caps never fall below the speed factor times one step's motion.
  const double translation_cap =
      std::max(options.translation_bound_cap_depth_ratio * prior.scene_depth,
               options.translation_speed_factor * prior.speed);
  const double rotation_cap = std::max(options.rotation_bound_cap_deg,
                                       options.rotation_speed_factor * prior.angular_speed_deg);
  result.translation_bound =
      std::min(options.max_translation_change_depth_ratio * prior.scene_depth +
                   options.translation_speed_factor * prior.speed * steps,
               translation_cap);
  result.rotation_bound_deg =
      std::min(options.max_rotation_change_deg +
                   options.rotation_speed_factor * prior.angular_speed_deg * steps,
               rotation_cap);
  result.plausible = result.translation_change <= result.translation_bound &&
                     result.rotation_change_deg <= result.rotation_bound_deg;
  return result;
}

bool PieceContradictsBothSides(const MotionPrior& before_from_piece, const Rigid3d& before,
                               const MotionPrior& after_from_piece, const Rigid3d& after,
                               const MotionCheckOptions& options) {
  const auto beyond = [&options](const MotionPrior& prior, const Rigid3d& side) {
    const MotionCheckResult check = CheckMotion(prior, side, options);
    return check.translation_change > check.translation_bound;
  };
  return beyond(before_from_piece, before) && beyond(after_from_piece, after);
}

double PlaceConfidence(size_t num_inliers, size_t min_num_inliers, bool anchor, bool trusted,
                       double rival_ratio) {
  const double support =
      anchor ? 1.0
             : std::min(1.0, static_cast<double>(num_inliers) /
                                 (2.0 * static_cast<double>(std::max<size_t>(min_num_inliers, 1))));
  const double certainty = trusted ? 1.0 : 0.5 * std::clamp(1.0 - rival_ratio, 0.0, 1.0);
  return support * certainty;
}

}  // namespace anchorloc
