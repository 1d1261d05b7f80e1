#include "sfm/floating_piece.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "estimators/bundle_adjustment.h"
#include "estimators/cost_functions.h"
#include "estimators/ransac.h"
#include "estimators/similarity_transform.h"
#include "estimators/track_builder.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

uint64_t ObservationKey(size_t frame, point2D_t point2D_idx) {
  return (static_cast<uint64_t>(frame) << 32) | static_cast<uint64_t>(point2D_idx);
}

// The piece under construction: tracks over the frames, the poses found and
// the points triangulated so far.
class PieceBuilder {
 public:
  PieceBuilder(const std::vector<PieceFrame>& frames, const std::vector<PieceMatches>& matches,
               const FloatingPieceOptions& options)
      : frames_(frames), options_(options) {
    TrackBuilder builder;
    for (const PieceMatches& pair : matches) {
      for (const FeatureMatch& match : pair.matches) {
        builder.AddCorrespondence(static_cast<image_t>(pair.frame1), match.point2D_idx1,
                                  static_cast<image_t>(pair.frame2), match.point2D_idx2);
      }
    }
    TrackBuilderOptions track_options;
    track_options.trim_inconsistent_tracks = true;
    tracks_ = builder.Build(track_options);
    for (size_t t = 0; t < tracks_.size(); ++t) {
      for (const TrackElement& element : tracks_[t]) {
        track_of_.emplace(ObservationKey(element.image_id, element.point2D_idx), t);
      }
    }
    points_.resize(tracks_.size());
    poses_.resize(frames.size());
  }

  // Poses the pair at identity and its relative pose and triangulates their
  // tracks; false (nothing kept) if the pose fails or the baseline is short.
  bool Start(const PieceMatches& pair) {
    std::vector<Eigen::Vector2d> points1, points2;
    for (const FeatureMatch& match : pair.matches) {
      points1.push_back(frames_[pair.frame1].keypoints[match.point2D_idx1]);
      points2.push_back(frames_[pair.frame2].keypoints[match.point2D_idx2]);
    }
    const std::optional<RelativePoseResult> relative =
        EstimateRelativePose(options_.initial_pose, *frames_[pair.frame1].camera,
                             *frames_[pair.frame2].camera, points1, points2);
    if (!relative) return false;
    poses_[pair.frame1] = Rigid3d();
    poses_[pair.frame2] = relative->cam2_from_cam1;
    first_frame_ = pair.frame1;
    second_frame_ = pair.frame2;
    TriangulateNewTracks();
    std::vector<double> angles;
    const Eigen::Vector3d center1 = ProjectionCenter(*poses_[pair.frame1]);
    const Eigen::Vector3d center2 = ProjectionCenter(*poses_[pair.frame2]);
    for (const std::optional<Eigen::Vector3d>& point : points_) {
      if (point) angles.push_back(CalculateTriangulationAngle(center1, center2, *point));
    }
    if (angles.size() >= options_.pose.min_num_inliers) {
      std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
      if (angles[angles.size() / 2] * 180.0 / M_PI >= options_.min_initial_angle_deg) {
        Adjust();
        return true;
      }
    }
    std::fill(poses_.begin(), poses_.end(), std::nullopt);
    std::fill(points_.begin(), points_.end(), std::nullopt);
    return false;
  }

  // Registers the frame with the most keypoints on points, one at a time,
  // until none registers.
  void Grow() {
    std::vector<char> failed(frames_.size(), 0);
    while (true) {
      size_t best = frames_.size();
      size_t best_count = 0;
      for (size_t f = 0; f < frames_.size(); ++f) {
        if (poses_[f] || failed[f]) continue;
        const size_t count = PointObservations(f, nullptr, nullptr);
        if (count > best_count) {
          best_count = count;
          best = f;
        }
      }
      if (best == frames_.size() || best_count < options_.pose.min_num_inliers) return;
      std::vector<Eigen::Vector2d> points2D;
      std::vector<Eigen::Vector3d> points3D;
      PointObservations(best, &points2D, &points3D);
      const std::optional<FramePoseEstimate> estimate =
          EstimateFramePose(*frames_[best].camera, points2D, points3D, options_.pose);
      if (!estimate) {
        failed[best] = 1;
        continue;
      }
      poses_[best] = estimate->cam_from_world;
      TriangulateNewTracks();
      Adjust();
    }
  }

  // Bundle adjustment of the posed frames and the points (Cauchy loss at
  // 1 px); the first frame's pose is held, and the second's largest
  // translation component (the scale), as colmap holds a two-view start.
  void Adjust() {
    Reconstruction model;
    std::map<const Camera*, camera_t> camera_ids;
    BundleAdjustmentConfig config;
    for (size_t f = 0; f < frames_.size(); ++f) {
      if (!poses_[f]) continue;
      auto [it, added] = camera_ids.emplace(frames_[f].camera, camera_ids.size() + 1);
      if (added) {
        Camera camera = *frames_[f].camera;
        camera.camera_id = it->second;
        model.AddCamera(camera);
      }
      Image image;
      image.image_id = static_cast<image_t>(f + 1);
      image.camera_id = it->second;
      image.cam_from_world = *poses_[f];
      image.points2D.resize(frames_[f].keypoints.size());
      for (size_t k = 0; k < frames_[f].keypoints.size(); ++k) {
        image.points2D[k].xy = frames_[f].keypoints[k];
      }
      model.AddImage(image);
      config.AddImage(image.image_id);
      if (f == first_frame_) config.SetConstantCamPose(image.image_id);
      if (f == second_frame_) {
        Eigen::Index largest = 0;
        image.cam_from_world.translation.cwiseAbs().maxCoeff(&largest);
        config.SetConstantCamTranslationComponents(image.image_id, {static_cast<int>(largest)});
      }
    }
    std::vector<std::pair<size_t, point3D_t>> point_ids;
    for (size_t t = 0; t < tracks_.size(); ++t) {
      if (!points_[t]) continue;
      std::vector<TrackElement> track;
      for (const TrackElement& element : tracks_[t]) {
        if (poses_[element.image_id]) track.push_back({element.image_id + 1, element.point2D_idx});
      }
      point_ids.emplace_back(t, model.AddPoint3D(*points_[t], track));
    }
    BundleAdjustmentOptions options;
    options.loss_function_type = BundleAdjustmentOptions::LossFunctionType::kCauchy;
    options.max_num_iterations = 50;
    // Until the poses settle, as in the registration adjustments: with the
    // gauge held, the last iterations move far points along their rays.
    options.pose_change_tolerance = 1e-5;
    options.num_threads = 1;
    if (!BundleAdjust(options, config, &model).IsUsable()) return;
    for (size_t f = 0; f < frames_.size(); ++f) {
      if (poses_[f]) poses_[f] = model.GetImage(static_cast<image_t>(f + 1)).cam_from_world;
    }
    for (const auto& [t, id] : point_ids) points_[t] = model.GetPoint3D(id).xyz;
  }

  FloatingPiece Result() const {
    FloatingPiece piece;
    piece.cams_from_piece = poses_;
    for (const std::optional<Rigid3d>& pose : poses_) piece.num_frames += pose ? 1 : 0;
    for (size_t t = 0; t < tracks_.size(); ++t) {
      if (!points_[t]) continue;
      piece.points.push_back(*points_[t]);
      piece.tracks.emplace_back();
      for (const TrackElement& element : tracks_[t]) {
        if (poses_[element.image_id])
          piece.tracks.back().emplace_back(element.image_id, element.point2D_idx);
      }
    }
    return piece;
  }

 private:
  // The frame's keypoints on triangulated tracks (appended if not null);
  // returns their number.
  size_t PointObservations(size_t frame, std::vector<Eigen::Vector2d>* points2D,
                           std::vector<Eigen::Vector3d>* points3D) const {
    size_t count = 0;
    for (point2D_t k = 0; k < frames_[frame].keypoints.size(); ++k) {
      const auto it = track_of_.find(ObservationKey(frame, k));
      if (it == track_of_.end() || !points_[it->second]) continue;
      ++count;
      if (points2D != nullptr) {
        points2D->push_back(frames_[frame].keypoints[k]);
        points3D->push_back(*points_[it->second]);
      }
    }
    return count;
  }

  // Triangulates every track not yet triangulated that two posed frames see.
  void TriangulateNewTracks() {
    for (size_t t = 0; t < tracks_.size(); ++t) {
      if (points_[t]) continue;
      std::vector<TriangulationObservation> observations;
      for (const TrackElement& element : tracks_[t]) {
        if (!poses_[element.image_id]) continue;
        TriangulationObservation observation;
        observation.cam_from_world = *poses_[element.image_id];
        observation.camera = frames_[element.image_id].camera;
        observation.point2D = frames_[element.image_id].keypoints[element.point2D_idx];
        observations.push_back(observation);
      }
      if (observations.size() >= 2)
        points_[t] = TriangulatePoint(observations, options_.triangulation);
    }
  }

  const std::vector<PieceFrame>& frames_;
  const FloatingPieceOptions& options_;
  std::vector<std::vector<TrackElement>> tracks_;
  std::unordered_map<uint64_t, size_t> track_of_;
  std::vector<std::optional<Eigen::Vector3d>> points_;  // per track
  std::vector<std::optional<Rigid3d>> poses_;           // per frame
  size_t first_frame_ = 0;                              // held in the adjustments
  size_t second_frame_ = 0;                             // its scale held (one component)
};

// A piece point seen in a frame at a pixel, and the world point its keypoint
// corresponds to: one pair of the placement's RANSAC.
struct PieceObservation {
  Eigen::Vector3d piece_point;
  size_t frame = 0;
  Eigen::Vector2d pixel;
};

// RANSAC estimator (estimators/ransac.h) of world_from_piece: Umeyama on 3 or
// more (piece point, world point) pairs; residual = the squared pixel error
// of the world point in the observation's frame under the placed piece.
class PiecePlacementEstimator {
 public:
  static const int kMinNumSamples = 3;
  using X_t = PieceObservation;
  using Y_t = Eigen::Vector3d;
  using M_t = Sim3d;

  PiecePlacementEstimator() = default;
  PiecePlacementEstimator(const FloatingPiece* piece, const std::vector<PieceFrame>* frames)
      : piece_(piece), frames_(frames) {}

  void Estimate(const std::vector<X_t>& observations, const std::vector<Y_t>& world_points,
                std::vector<M_t>* models) const {
    models->clear();
    std::vector<Eigen::Vector3d> piece_points;
    for (const PieceObservation& observation : observations) {
      piece_points.push_back(observation.piece_point);
    }
    const std::optional<Sim3d> transform = EstimateSimilarityTransform(piece_points, world_points);
    if (transform && transform->scale > 0.0) models->push_back(*transform);
  }

  void Residuals(const std::vector<X_t>& observations, const std::vector<Y_t>& world_points,
                 const M_t& world_from_piece, std::vector<double>* residuals) const {
    residuals->resize(observations.size());
    std::vector<std::optional<Rigid3d>> cams_from_world(frames_->size());
    for (size_t f = 0; f < frames_->size(); ++f) {
      if (piece_->cams_from_piece[f]) {
        cams_from_world[f] = CamFromWorld(*piece_->cams_from_piece[f], world_from_piece);
      }
    }
    for (size_t i = 0; i < observations.size(); ++i) {
      const PieceObservation& observation = observations[i];
      const Eigen::Vector3d in_cam = *cams_from_world[observation.frame] * world_points[i];
      if (in_cam.z() <= 0) {
        (*residuals)[i] = std::numeric_limits<double>::max();
        continue;
      }
      (*residuals)[i] =
          ((*frames_)[observation.frame].camera->ImgFromCam(in_cam) - observation.pixel)
              .squaredNorm();
    }
  }

 private:
  const FloatingPiece* piece_ = nullptr;
  const std::vector<PieceFrame>* frames_ = nullptr;
};

// Pixel residual of a world point seen by a piece frame under a variable
// world_from_piece: rotation (4, Eigen x, y, z, w), translation (3) and log
// scale (1). The frame's pose in the piece and its intrinsics are copied in.
template <typename CameraModel>
class PlacementReprojectionFunctor {
 public:
  PlacementReprojectionFunctor(const Rigid3d& cam_from_piece, const std::vector<double>& params,
                               const Eigen::Vector3d& world_point, const Eigen::Vector2d& pixel)
      : rotation_(cam_from_piece.rotation.toRotationMatrix()),
        translation_(cam_from_piece.translation),
        params_(params),
        world_point_(world_point),
        pixel_(pixel) {}

  template <typename T>
  bool operator()(const T* const rotation_coeffs, const T* const translation,
                  const T* const log_scale, T* residuals) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(rotation_coeffs);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(translation);
    // The world point in the piece: R^T (X - t) / s.
    const Eigen::Matrix<T, 3, 1> in_piece =
        rotation.conjugate() * (world_point_.cast<T>() - t) * ceres::exp(-log_scale[0]);
    const Eigen::Matrix<T, 3, 1> in_cam = rotation_.cast<T>() * in_piece + translation_.cast<T>();
    std::vector<T> params(params_.begin(), params_.end());
    CameraModel::ImgFromCam(params.data(), in_cam[0], in_cam[1], in_cam[2], &residuals[0],
                            &residuals[1]);
    residuals[0] -= T(pixel_.x());
    residuals[1] -= T(pixel_.y());
    return true;
  }

 private:
  const Eigen::Matrix3d rotation_;
  const Eigen::Vector3d translation_;
  const std::vector<double> params_;
  const Eigen::Vector3d world_point_;
  const Eigen::Vector2d pixel_;
};

// Refines world_from_piece on the reprojection of the inlier pairs in their
// frames (Cauchy loss at 1 px): the placement's least squares in the images,
// where Umeyama's is in 3D. Unchanged if Ceres finds no usable solution.
void RefinePlacement(const FloatingPiece& piece, const std::vector<PieceFrame>& frames,
                     const std::vector<PieceObservation>& observations,
                     const std::vector<Eigen::Vector3d>& world_points,
                     const std::vector<char>& inlier_mask, Sim3d* world_from_piece) {
  Eigen::Quaterniond rotation = world_from_piece->rotation.normalized();
  Eigen::Vector3d translation = world_from_piece->translation;
  double log_scale = std::log(world_from_piece->scale);
  ceres::Problem problem;
  ceres::LossFunction* loss = new ceres::CauchyLoss(1.0);
  for (size_t i = 0; i < observations.size(); ++i) {
    if (!inlier_mask[i]) continue;
    const PieceObservation& observation = observations[i];
    const Camera& camera = *frames[observation.frame].camera;
    VisitCameraModel(camera.model_id, [&](auto model) {
      using CameraModel = decltype(model);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PlacementReprojectionFunctor<CameraModel>, 2, 4, 3, 1>(
              new PlacementReprojectionFunctor<CameraModel>(
                  *piece.cams_from_piece[observation.frame], camera.params, world_points[i],
                  observation.pixel)),
          loss, rotation.coeffs().data(), translation.data(), &log_scale);
    });
  }
  if (problem.NumResidualBlocks() < 4) return;
  problem.SetManifold(rotation.coeffs().data(), new ceres::EigenQuaternionManifold);
  const ceres::Solver::Options solver_options = SmallProblemSolverOptions(50);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable() || !rotation.coeffs().allFinite() || !translation.allFinite() ||
      !std::isfinite(log_scale)) {
    return;
  }
  *world_from_piece = Sim3d(std::exp(log_scale), rotation.normalized(), translation);
}

}  // namespace

FloatingPieceOptions::FloatingPieceOptions() {
  // A piece's frames are weak one by one: fewer inliers than tracking asks,
  // among its own points (whose errors are its frames' own).
  pose.min_num_inliers = 15;
  pose.max_error_px = 4.0;
}

bool FloatingPieceOptions::Check() const {
  CHECK_OPTION_NESTED(initial_pose);
  CHECK_OPTION_GE(min_initial_angle_deg, 0.0);
  CHECK_OPTION_GE(max_initial_pairs, 1);
  CHECK_OPTION_NESTED(pose);
  CHECK_OPTION_NESTED(triangulation);
  return true;
}

std::optional<FloatingPiece> BuildFloatingPiece(const std::vector<PieceFrame>& frames,
                                                const std::vector<PieceMatches>& matches,
                                                const FloatingPieceOptions& options) {
  ThrowIfInvalid(options, "FloatingPieceOptions (BuildFloatingPiece)");
  for (size_t f = 0; f < frames.size(); ++f) {
    if (frames[f].camera == nullptr) ThrowError("BuildFloatingPiece: frame ", f, " has no camera");
  }
  for (const PieceMatches& pair : matches) {
    if (pair.frame1 >= frames.size() || pair.frame2 >= frames.size() ||
        pair.frame1 == pair.frame2) {
      ThrowError("BuildFloatingPiece: a match pair (", pair.frame1, ", ", pair.frame2,
                 ") is not two of the ", frames.size(), " frames");
    }
    for (const FeatureMatch& match : pair.matches) {
      if (match.point2D_idx1 >= frames[pair.frame1].keypoints.size() ||
          match.point2D_idx2 >= frames[pair.frame2].keypoints.size()) {
        ThrowError("BuildFloatingPiece: a match of frames ", pair.frame1, " and ", pair.frame2,
                   " has a keypoint out of range");
      }
    }
  }
  std::vector<const PieceMatches*> pairs;
  for (const PieceMatches& pair : matches) pairs.push_back(&pair);
  std::stable_sort(pairs.begin(), pairs.end(), [](const PieceMatches* a, const PieceMatches* b) {
    return a->matches.size() > b->matches.size();
  });
  // The largest piece from any of the first pairs (a pair inside a turn on
  // the spot starts nothing; one at a stretch's end may start a piece that
  // cannot reach the rest).
  std::optional<FloatingPiece> best;
  const size_t num_tried = std::min(pairs.size(), static_cast<size_t>(options.max_initial_pairs));
  for (size_t p = 0; p < num_tried; ++p) {
    PieceBuilder builder(frames, matches, options);
    if (!builder.Start(*pairs[p])) continue;
    builder.Grow();
    FloatingPiece piece = builder.Result();
    if (!best || piece.num_frames > best->num_frames) best = std::move(piece);
    if (best->num_frames == frames.size()) break;
  }
  return best;
}

bool PiecePlacementOptions::Check() const {
  CHECK_OPTION_GT(max_error_px, 0.0);
  CHECK_OPTION_GE(min_num_inliers, 3);
  CHECK_OPTION_GT(min_inlier_ratio, 0.0);
  CHECK_OPTION_LE(min_inlier_ratio, 1.0);
  CHECK_OPTION_GE(max_num_trials, 1);
  return true;
}

Rigid3d CamFromWorld(const Rigid3d& cam_from_piece, const Sim3d& world_from_piece) {
  // x = R_c (R_s^T (X - t_s) / s) + t_c, times s (the same pixel):
  // R_c R_s^T X + s t_c - R_c R_s^T t_s.
  const Eigen::Quaterniond rotation =
      (cam_from_piece.rotation * world_from_piece.rotation.conjugate()).normalized();
  return Rigid3d(rotation, world_from_piece.scale * cam_from_piece.translation -
                               (rotation * world_from_piece.translation));
}

std::optional<PiecePlacement> PlacePiece(
    const FloatingPiece& piece, const std::vector<PieceFrame>& frames,
    const std::vector<PieceWorldCorrespondence>& correspondences,
    const PiecePlacementOptions& options) {
  ThrowIfInvalid(options, "PiecePlacementOptions (PlacePiece)");
  if (piece.cams_from_piece.size() != frames.size()) {
    ThrowError("PlacePiece: the piece has ", piece.cams_from_piece.size(), " frames, not ",
               frames.size());
  }
  std::unordered_map<uint64_t, size_t> point_of;
  for (size_t p = 0; p < piece.tracks.size(); ++p) {
    for (const auto& [frame, point2D_idx] : piece.tracks[p]) {
      point_of.emplace(ObservationKey(frame, point2D_idx), p);
    }
  }
  std::vector<PieceObservation> observations;
  std::vector<Eigen::Vector3d> world_points;
  std::vector<size_t> used;  // correspondence index of each pair
  for (size_t i = 0; i < correspondences.size(); ++i) {
    const PieceWorldCorrespondence& c = correspondences[i];
    if (c.frame >= frames.size() || !piece.cams_from_piece[c.frame]) continue;
    const auto it = point_of.find(ObservationKey(c.frame, c.point2D_idx));
    if (it == point_of.end() || c.point2D_idx >= frames[c.frame].keypoints.size()) continue;
    observations.push_back(
        {piece.points[it->second], c.frame, frames[c.frame].keypoints[c.point2D_idx]});
    world_points.push_back(c.world_point);
    used.push_back(i);
  }
  if (observations.size() < options.min_num_inliers) return std::nullopt;
  RANSACOptions ransac_options;
  ransac_options.max_error = options.max_error_px;
  ransac_options.min_inlier_ratio = options.min_inlier_ratio;
  ransac_options.max_num_trials = options.max_num_trials;
  ransac_options.random_seed = options.random_seed;
  LORANSAC<PiecePlacementEstimator, PiecePlacementEstimator> ransac(ransac_options);
  ransac.estimator = PiecePlacementEstimator(&piece, &frames);
  ransac.local_estimator = PiecePlacementEstimator(&piece, &frames);
  const auto report = ransac.Estimate(observations, world_points);
  if (!report.success || report.support.num_inliers < options.min_num_inliers) return std::nullopt;

  PiecePlacement placement;
  placement.world_from_piece = report.model;
  RefinePlacement(piece, frames, observations, world_points, report.inlier_mask,
                  &placement.world_from_piece);
  // The inliers under the refined placement.
  std::vector<double> residuals;
  ransac.estimator.Residuals(observations, world_points, placement.world_from_piece, &residuals);
  std::vector<char> inliers(observations.size(), 0);
  for (size_t j = 0; j < observations.size(); ++j) {
    inliers[j] = residuals[j] <= options.max_error_px * options.max_error_px ? 1 : 0;
  }
  placement.cams_from_world.resize(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    if (piece.cams_from_piece[f]) {
      placement.cams_from_world[f] =
          CamFromWorld(*piece.cams_from_piece[f], placement.world_from_piece);
    }
  }
  placement.inlier_mask.assign(correspondences.size(), 0);
  placement.num_frame_inliers.assign(frames.size(), 0);
  for (size_t j = 0; j < used.size(); ++j) {
    if (!inliers[j]) continue;
    placement.inlier_mask[used[j]] = 1;
    ++placement.num_inliers;
    ++placement.num_frame_inliers[observations[j].frame];
  }
  if (placement.num_inliers < options.min_num_inliers) return std::nullopt;
  return placement;
}

}  // namespace anchorloc
