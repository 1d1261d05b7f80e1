#include "eval/trajectory_alignment.h"

#include <glog/logging.h>

#include "estimators/similarity_transform.h"

namespace anchorloc {
namespace {

// Least-squares fit on the given pairs, as a similarity either way.
std::optional<Sim3d> FitLeastSquares(AlignmentType type, const std::vector<Eigen::Vector3d>& src,
                                     const std::vector<Eigen::Vector3d>& dst) {
  if (type == AlignmentType::kSim3) return EstimateSimilarityTransform(src, dst);
  const std::optional<Rigid3d> rigid = EstimateRigidTransform(src, dst);
  if (!rigid) return std::nullopt;
  return Sim3d(*rigid);
}

}  // namespace

AlignmentResult AlignCameraCenters(const std::vector<Eigen::Vector3d>& estimate_centers,
                                   const std::vector<Eigen::Vector3d>& truth_centers,
                                   const EvaluationOptions& options,
                                   std::vector<char>* inlier_mask) {
  CHECK_EQ(estimate_centers.size(), truth_centers.size());
  const size_t num_pairs = estimate_centers.size();
  AlignmentResult result;
  result.type = options.alignment;
  result.num_common_frames = num_pairs;
  inlier_mask->assign(num_pairs, 0);
  if (options.alignment == AlignmentType::kNone) {
    result.success = true;
    inlier_mask->assign(num_pairs, 1);
    result.num_inliers = num_pairs;
    return result;
  }
  if (num_pairs < static_cast<size_t>(options.alignment_min_num_frames)) return result;

  // The inlier threshold is a distance in the truth's units.
  const double max_error = options.alignment_max_error_mm / options.mm_per_unit;
  RANSACOptions ransac_options;
  ransac_options.max_error = max_error;
  ransac_options.confidence = options.alignment_confidence;
  ransac_options.max_num_trials = static_cast<size_t>(options.alignment_max_num_trials);
  ransac_options.random_seed = static_cast<int64_t>(options.random_seed);

  std::vector<char> ransac_mask;
  if (options.alignment == AlignmentType::kSim3) {
    const auto robust =
        EstimateSimilarityTransformRobust(ransac_options, estimate_centers, truth_centers);
    if (!robust) return result;
    ransac_mask = robust->inlier_mask;
  } else {
    const auto robust =
        EstimateRigidTransformRobust(ransac_options, estimate_centers, truth_centers);
    if (!robust) return result;
    ransac_mask = robust->inlier_mask;
  }

  // Final least-squares fit on the RANSAC inliers, so that the reported
  // transform is the plain Umeyama solution of the frames it explains.
  std::vector<Eigen::Vector3d> src;
  std::vector<Eigen::Vector3d> dst;
  for (size_t i = 0; i < num_pairs; ++i) {
    if (ransac_mask[i] == 0) continue;
    src.push_back(estimate_centers[i]);
    dst.push_back(truth_centers[i]);
  }
  const std::optional<Sim3d> fit = FitLeastSquares(options.alignment, src, dst);
  if (!fit) return result;
  for (size_t i = 0; i < num_pairs; ++i) {
    if (((*fit) * estimate_centers[i] - truth_centers[i]).norm() <= max_error) {
      (*inlier_mask)[i] = 1;
      ++result.num_inliers;
    }
  }
  if (result.num_inliers < 3) {
    inlier_mask->assign(num_pairs, 0);
    result.num_inliers = 0;
    return result;
  }
  result.truth_from_estimate_world = *fit;
  result.success = true;
  return result;
}

}  // namespace anchorloc
