#include "eval/trajectory_alignment.h"

#include <glog/logging.h>

namespace anchorloc {

AlignmentResult AlignCameraCenters(const std::vector<Eigen::Vector3d>& estimate_centers,
                                   const std::vector<Eigen::Vector3d>& truth_centers,
                                   const EvaluationOptions& options,
                                   std::vector<char>* inlier_mask) {
  CHECK_EQ(estimate_centers.size(), truth_centers.size());
  AlignmentResult result;
  result.type = options.alignment;
  result.num_common_frames = estimate_centers.size();
  inlier_mask->assign(estimate_centers.size(), 0);
  if (options.alignment == AlignmentType::kNone) {
    result.success = true;
    inlier_mask->assign(estimate_centers.size(), 1);
    result.num_inliers = estimate_centers.size();
    return result;
  }
  // se3/sim3 wait for estimators/similarity_transform.h.
  return result;
}

}  // namespace anchorloc
