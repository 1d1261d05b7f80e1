// Alignment of an estimated trajectory to the truth from corresponding camera
// centres: a rigid (se3) or similarity (sim3) transform fitted by Umeyama's
// method (Umeyama, "Least-squares estimation of transformation parameters
// between two point patterns", TPAMI 1991) inside LO-RANSAC, so that wrongly
// registered cameras do not bend the fit.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "eval/trajectory_evaluation.h"

namespace anchorloc {

// Fits truth_from_estimate_world mapping estimate_centers[i] onto
// truth_centers[i] (both in model units) as options.alignment says; kNone
// gives the identity with every pair an inlier. Fails (success = false) with
// fewer than options.alignment_min_num_frames pairs, degenerate (collinear)
// centres, or fewer than 3 RANSAC inliers.
// @param inlier_mask resized to the pair count; != 0 for pairs within
//        options.alignment_max_error_mm after the final fit.
AlignmentResult AlignCameraCenters(const std::vector<Eigen::Vector3d>& estimate_centers,
                                   const std::vector<Eigen::Vector3d>& truth_centers,
                                   const EvaluationOptions& options,
                                   std::vector<char>* inlier_mask);

}  // namespace anchorloc
