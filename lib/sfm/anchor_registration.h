// Anchor registration (Taira et al., Sec. 2.1): key frames whose place is
// roughly known are registered to the reference model. Each anchor is matched
// with reference images (those listed for it, else its verified partners in
// the database), 2D-3D correspondences are collected through the reference
// observations, P3P LO-RANSAC and a refinement give its pose; then new points
// are triangulated among anchors and reference images and a bundle
// adjustment refines the anchors and new points with every reference pose,
// intrinsic and point held constant.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "geometry/rigid3.h"
#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/candidate_matching.h"
#include "sfm/frame_pose.h"
#include "sfm/frame_triangulation.h"
#include "sfm/registration_bundle.h"

namespace anchorloc {

// One line of an anchor list: the anchor's image name, then optionally the
// reference images near its known place (the "location knowledge").
struct AnchorSpec {
  std::string name;
  std::vector<std::string> reference_names;
};

// Reads an anchor list: `anchor_name [reference_name ...]` a line, fields
// separated by whitespace, blank lines and '#' comments skipped. Throws
// naming the file and line if an anchor appears twice or the list is empty.
std::vector<AnchorSpec> ReadAnchorList(const std::filesystem::path& path);

// Location knowledge given once for every anchor: the images of
// `place_names` that `model` holds become the listed reference images of each
// anchor that lists none (an annotator's frames of the insert point, say).
// Returns the names the model lacks, skipped (the mapper need not register
// every annotated frame). Throws if `place_names` is empty or none of them is
// in the model.
std::vector<std::string> ListPlaceImages(const Reconstruction& model,
                                         const std::vector<std::string>& place_names,
                                         std::vector<AnchorSpec>* anchors);

// When two anchors close in time are consistent.
struct AnchorConsistencyOptions {
  // Anchors at most this many frames apart (in the time order of the
  // non-reference database images, by name) are compared.
  int max_frame_gap = 10;
  // Consistent: rotations within this angle (degrees; a repeated part of a
  // ring of 20 is 18 degrees away) and centres within this fraction of the
  // median scene depth of the two anchors.
  double max_rotation_deg = 10.0;
  double max_distance_depth_ratio = 0.5;
  // A group rejects an anchor near it only with at least this many times the
  // inliers of the anchor's own group: anchors that merely fall apart by the
  // motion between them (each its own group, alike in support) both stay.
  double min_support_ratio = 1.2;

  bool Check() const;
};

// One anchor pose for FindConsistentAnchors.
struct AnchorPose {
  size_t frame_index = 0;  // position in time order
  Rigid3d cam_from_world;
  double scene_depth = 0.0;  // median depth of its inlier points (model units)
  size_t num_inliers = 1;    // of its pose: the support the group sums
};

// Groups anchors into chains of pairwise consistent anchors within
// max_frame_gap of each other; an anchor is kept (true) unless a group with
// min_support_ratio times its group's inliers in all has a member within
// max_frame_gap of it. A pose found
// at a repeated part elsewhere agrees with few of its neighbours, and its
// inliers are only the repeated structure's; the true place also matches the
// unique part, so two weak wrong poses do not outvote a strong right one.
std::vector<bool> FindConsistentAnchors(const std::vector<AnchorPose>& anchors,
                                        const AnchorConsistencyOptions& options);

struct AnchorRegistrationOptions {
  // Verified database partners tried per anchor without listed references,
  // best (most inliers) first.
  int max_num_candidates = 30;
  // Matching: database inliers where present, else brute force (ratio 0.8,
  // max distance 0.7 rad, cross check).
  CandidateMatchingOptions matching;
  // 3D points kept per keypoint (by votes) for RANSAC to choose from.
  int max_correspondences_per_keypoint = 4;
  // Pose: RANSAC threshold 8 px, >= 30 inliers.
  FramePoseOptions pose;
  // Triangulate new points among anchors and reference images.
  bool triangulate = true;
  FrameTriangulationOptions triangulation;
  // Bundle-adjust anchors and new points (reference frozen).
  bool bundle_adjust = true;
  RegistrationBundleOptions bundle;
  // An anchor camera missing from the model takes the intrinsics of the
  // reference camera of its model and size (see AddCameraIfMissing).
  bool intrinsics_from_reference = true;
  // Refine the intrinsics of anchor cameras no reference image uses.
  bool refine_intrinsics = false;
  // Images whose features stay in memory.
  int feature_cache_size = 256;
  // Anchors must agree with the anchors near them in time: see
  // AnchorConsistencyOptions and FindConsistentAnchors.
  bool reject_inconsistent = true;
  AnchorConsistencyOptions consistency;

  bool Check() const;
};

// What happened to one anchor.
struct AnchorResult {
  std::string name;
  image_t image_id = kInvalidImageId;
  bool registered = false;
  std::string failure;  // why not, if not registered
  size_t num_candidates = 0;
  size_t num_matched_candidates = 0;
  size_t num_correspondences = 0;
  size_t num_inliers = 0;
  double mean_reproj_error_px = 0.0;
  double time_ms = 0.0;
};

struct AnchorRegistrationSummary {
  std::vector<AnchorResult> anchors;  // in list order
  size_t num_registered = 0;
  size_t num_new_points = 0;
  RegistrationBundleSummary bundle;
};

// Registers the anchors into `model` (the reference: every image of it) in
// place. Listed reference images the model lacks are skipped (an anchor
// with none left fails). Throws anchorloc::Error if an anchor is unknown or
// already in the model, or the model does not belong to the database.
// Anchors that fail are reported, not thrown.
AnchorRegistrationSummary RegisterAnchors(const Database& database,
                                          const std::vector<AnchorSpec>& anchors,
                                          const AnchorRegistrationOptions& options,
                                          Reconstruction* model);

}  // namespace anchorloc
