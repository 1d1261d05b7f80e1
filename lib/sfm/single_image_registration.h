// Single-image registration, the baseline of Taira et al. (Sec. 3,
// "Results"): each frame alone, with no temporal or spatial prior, is matched
// with its 20 best reference images by retrieval; the matches lead through
// the reference points to 2D-3D correspondences and a P3P LO-RANSAC pose
// (Persson & Nordberg 2018; Chum et al. 2003), refined on its inliers. No
// point is triangulated and no bundle adjustment runs: a frame's result never
// depends on another frame's.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/candidate_matching.h"
#include "sfm/frame_pose.h"
#include "sfm/registration_log.h"

namespace anchorloc {

struct SingleImageRegistrationOptions {
  // Reference images matched to each frame: the most verified matches in the
  // database (or the best of --retrieval_list_path), paper: 20.
  int num_retrieval_candidates = 20;
  // Matching: database inliers where the pair has them, else brute force
  // with Lowe's ratio test (no prior, so never guided); computed pairs need
  // >= 15 matches.
  CandidateMatchingOptions matching;
  // 3D points kept per keypoint (by votes) for RANSAC to choose from.
  int max_correspondences_per_keypoint = 4;
  // Pose: RANSAC threshold 8 px, >= 30 inliers.
  FramePoseOptions pose;
  // A frame camera missing from the model takes the intrinsics of the
  // reference camera of its model and size (see AddCameraIfMissing).
  bool intrinsics_from_reference = true;
  // Images whose features stay in memory.
  int feature_cache_size = 256;

  bool Check() const;
};

struct SingleImageRegistrationSummary {
  // In frame order; num_retrieval counts the candidates with matches, the
  // other candidate counts stay 0; method is kSingleImage when registered
  // (kAnchor for frames already in the input model).
  std::vector<FrameRecord> frames;
  size_t num_registered = 0;
  double registration_time_s = 0.0;
};

// Registers each of `frame_names` on its own into `model` (the reference, or
// an augmented model). Every image of the model that is not among the frames
// is reference; frames already in the model are kept as they are. A
// registered frame enters the model with its pose and its inlier keypoints
// linked to the reference points; no point, pose or camera of the input
// model changes. `retrieval` (may be empty) maps a frame to its retrieval
// list (image ids, best first), replacing the database ranking. `progress`
// (may be empty) is called after each frame. Throws anchorloc::Error if a
// frame is not in the database, is listed twice, or the model does not
// belong to the database.
SingleImageRegistrationSummary RegisterImagesIndependently(
    const Database& database, const std::vector<std::string>& frame_names,
    const SingleImageRegistrationOptions& options, Reconstruction* model,
    const std::map<image_t, std::vector<image_t>>& retrieval = {},
    const std::function<void(const RegistrationProgress&)>& progress = {});

}  // namespace anchorloc
