#include "eval/truth_check.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "eval/trajectory_evaluation.h"
#include "geometry/epipolar.h"
#include "scene/database.h"
#include "util/option_check.h"

namespace anchorloc {
bool TruthCheckOptions::Check() const {
  CHECK_OPTION_GT(max_error_px, 0);
  CHECK_OPTION_FINITE(max_error_px);
  CHECK_OPTION_GE(min_num_matches, 1);
  return true;
}

std::vector<const FrameTruthCheck*> TruthCheck::Disagreeing() const {
  std::vector<const FrameTruthCheck*> disagreeing;
  for (const FrameTruthCheck& frame : frames) {
    if (frame.disagrees) disagreeing.push_back(&frame);
  }
  return disagreeing;
}

double TruthCheck::MedianBestPairErrorPx() const {
  if (frames.empty()) return 0;
  std::vector<double> errors;
  for (const FrameTruthCheck& frame : frames) errors.push_back(frame.best_pair_error_px);
  return Median(std::move(errors));
}

TruthFrameMatches ReadTruthFrameMatches(const Database& database, const Trajectory& truth,
                                        bool by_base_name) {
  std::unordered_map<camera_t, Camera> cameras;
  for (Camera& camera : database.ReadAllCameras()) cameras[camera.camera_id] = std::move(camera);
  std::unordered_map<image_t, TruthFrameMatches::Image> frames;
  for (const DatabaseImage& image : database.ReadAllImages()) {
    std::string name = by_base_name ? BaseName(image.name) : image.name;
    const auto camera = cameras.find(image.camera_id);
    if (truth.Find(name) == nullptr || camera == cameras.end()) continue;
    frames[image.image_id] = {std::move(name), camera->second, {}};
  }
  TruthFrameMatches matches;
  for (const ImagePairCount& pair : database.ReadVerifiedImagePairs()) {
    if (!frames.count(pair.image_id1) || !frames.count(pair.image_id2)) continue;
    for (const image_t image_id : {pair.image_id1, pair.image_id2}) {
      if (matches.images.count(image_id)) continue;
      TruthFrameMatches::Image& image = matches.images[image_id] = frames.at(image_id);
      const FeatureKeypoints keypoints = database.ReadKeypoints(image_id);
      image.keypoints.reserve(keypoints.size());
      for (size_t k = 0; k < keypoints.size(); ++k) {
        image.keypoints.push_back(keypoints.xy.row(k).cast<double>());
      }
    }
    matches.pairs.push_back(
        {pair.image_id1, pair.image_id2,
         database.ReadTwoViewGeometry(pair.image_id1, pair.image_id2).inlier_matches});
  }
  return matches;
}

TruthCheck CheckTruthAgainstMatches(const Database& database, const Trajectory& truth,
                                    const TruthCheckOptions& options, bool by_base_name,
                                    const std::unordered_map<std::string, Camera>* truth_cameras) {
  return CheckTruthAgainstMatches(ReadTruthFrameMatches(database, truth, by_base_name), truth,
                                  options, truth_cameras);
}

TruthCheck CheckTruthAgainstMatches(const TruthFrameMatches& matches, const Trajectory& truth,
                                    const TruthCheckOptions& options,
                                    const std::unordered_map<std::string, Camera>* truth_cameras) {
  ThrowIfInvalid(options, "TruthCheckOptions");
  std::unordered_map<std::string, size_t> frame_of_name;
  for (size_t f = 0; f < truth.Size(); ++f) frame_of_name[truth.Names()[f]] = f;

  // Each image's frame, pose and camera, and its keypoints in normalized
  // coordinates (at its first pair).
  struct CheckedImage {
    size_t frame = 0;
    const Rigid3d* cam_from_world = nullptr;
    const Camera* camera = nullptr;
    std::vector<Eigen::Vector2d> rays;
    bool rays_made = false;
  };
  std::unordered_map<image_t, CheckedImage> images;
  for (const auto& [image_id, image] : matches.images) {
    const auto frame = frame_of_name.find(image.frame_name);
    if (frame == frame_of_name.end()) continue;
    CheckedImage& checked = images[image_id];
    checked.frame = frame->second;
    checked.cam_from_world = truth.Find(image.frame_name);
    checked.camera = &image.camera;
    if (truth_cameras != nullptr) {
      const auto truth_camera = truth_cameras->find(image.frame_name);
      if (truth_camera != truth_cameras->end()) checked.camera = &truth_camera->second;
    }
  }
  auto rays_of = [&](image_t image_id) -> const std::vector<Eigen::Vector2d>& {
    CheckedImage& image = images.at(image_id);
    const std::vector<Eigen::Vector2d>& keypoints = matches.images.at(image_id).keypoints;
    if (!image.rays_made) {
      image.rays.reserve(keypoints.size());
      for (const Eigen::Vector2d& keypoint : keypoints) {
        image.rays.push_back(image.camera->CamFromImg(keypoint));
      }
      image.rays_made = true;
    }
    return image.rays;
  };

  std::vector<std::vector<std::pair<double, size_t>>> pair_errors(truth.Size());
  TruthCheck check;
  check.max_error_px = options.max_error_px;
  for (const TruthFrameMatches::Pair& pair : matches.pairs) {
    if (pair.inlier_matches.rows() < options.min_num_matches) continue;
    if (!images.count(pair.image_id1) || !images.count(pair.image_id2)) continue;
    const CheckedImage& image1 = images.at(pair.image_id1);
    const CheckedImage& image2 = images.at(pair.image_id2);
    const Eigen::Vector3d centre1 = image1.cam_from_world->Inverse().translation;
    const Eigen::Vector3d centre2 = image2.cam_from_world->Inverse().translation;
    const double baseline = (centre1 - centre2).norm();
    if (!(baseline > 1e-9 * (centre1.norm() + centre2.norm() + 1.0))) continue;
    const Eigen::Matrix3d essential =
        EssentialMatrixFromPoses(*image1.cam_from_world, *image2.cam_from_world);
    const std::vector<Eigen::Vector2d>& rays1 = rays_of(pair.image_id1);
    const std::vector<Eigen::Vector2d>& rays2 = rays_of(pair.image_id2);
    const FeatureMatches& inliers = pair.inlier_matches;
    const double focal_px =
        0.5 * (image1.camera->MeanFocalLength() + image2.camera->MeanFocalLength());
    std::vector<double> errors;
    errors.reserve(inliers.rows());
    for (Eigen::Index m = 0; m < inliers.rows(); ++m) {
      if (inliers(m, 0) >= rays1.size() || inliers(m, 1) >= rays2.size()) continue;
      // A match at the epipoles of both images has no finite error.
      const double squared =
          SampsonSquaredError(essential, rays1[inliers(m, 0)], rays2[inliers(m, 1)]);
      if (!std::isfinite(squared)) continue;
      errors.push_back(focal_px * std::sqrt(squared));
    }
    if (errors.empty()) continue;
    const double error = Median(std::move(errors));
    pair_errors[image1.frame].push_back({error, image2.frame});
    pair_errors[image2.frame].push_back({error, image1.frame});
    ++check.num_pairs;
  }

  for (size_t f = 0; f < truth.Size(); ++f) {
    if (pair_errors[f].empty()) continue;
    FrameTruthCheck frame;
    frame.name = truth.Names()[f];
    frame.num_pairs = pair_errors[f].size();
    const auto best = std::min_element(pair_errors[f].begin(), pair_errors[f].end());
    frame.best_pair_error_px = best->first;
    frame.best_partner = truth.Names()[best->second];
    std::vector<double> errors;
    for (const auto& [error, partner] : pair_errors[f]) errors.push_back(error);
    frame.median_pair_error_px = Median(std::move(errors));
    frame.disagrees = frame.best_pair_error_px > options.max_error_px;
    check.frames.push_back(std::move(frame));
  }
  return check;
}

EstimateMatchCheck CheckEstimateAgainstMatches(
    const TruthFrameMatches& matches, const Trajectory& truth, const TruthCheck& truth_check,
    const Trajectory& estimate, const EstimateEvaluation& evaluation,
    const TruthCheckOptions& options, const std::unordered_map<std::string, Camera>* cameras) {
  EstimateMatchCheck result;
  const auto is_checked = [](const FrameEvaluation& frame) {
    return frame.registered && frame.has_truth;
  };
  if (!evaluation.alignment.success ||
      std::none_of(evaluation.frames.begin(), evaluation.frames.end(), is_checked)) {
    return result;
  }
  Trajectory posed;
  for (const std::string& name : truth.Names()) {
    const Rigid3d* estimated = estimate.Find(name);
    posed.Add(name, estimated != nullptr
                        ? TransformCamFromWorld(evaluation.alignment.truth_from_estimate_world,
                                                *estimated)
                        : *truth.Find(name));
  }
  const TruthCheck check = CheckTruthAgainstMatches(matches, posed, options, cameras);

  std::unordered_map<std::string, double> truth_error;
  for (const FrameTruthCheck& frame : truth_check.frames) {
    truth_error[frame.name] = frame.median_pair_error_px;
  }
  std::unordered_map<std::string, double> estimate_error;
  for (const FrameTruthCheck& frame : check.frames) {
    estimate_error[frame.name] = frame.median_pair_error_px;
  }
  std::vector<double> errors;
  std::vector<double> truth_errors;
  for (const FrameEvaluation& frame : evaluation.frames) {
    const auto at_estimate = estimate_error.find(frame.name);
    const auto at_truth = truth_error.find(frame.name);
    if (!is_checked(frame) || at_estimate == estimate_error.end() ||
        at_truth == truth_error.end()) {
      continue;
    }
    result.frames.push_back({frame.name, at_estimate->second, at_truth->second});
    errors.push_back(at_estimate->second);
    truth_errors.push_back(at_truth->second);
    // Lower beyond rounding (the aligned poses are recomputed).
    if (at_estimate->second < at_truth->second - 1e-9) ++result.num_below_truth;
  }
  result.num_frames = errors.size();
  if (!errors.empty()) {
    result.median_error_px = Median(std::move(errors));
    result.truth_median_error_px = Median(std::move(truth_errors));
  }
  return result;
}

}  // namespace anchorloc
