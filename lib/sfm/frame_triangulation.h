// Growing the model from a newly registered frame: its unmatched keypoints
// are linked to existing 3D points that its partners (registered images it
// has matches with) observe, partner keypoints are linked to the frame's
// points, and keypoints unseen in 3D are triangulated into new points
// (tracks by union-find over the matches, multi-view DLT + refinement with
// angle, depth and reprojection checks; Schoenberger & Frahm, CVPR 2016).
#pragma once

#include <functional>
#include <vector>

#include "estimators/triangulation.h"
#include "features/types.h"
#include "scene/reconstruction.h"
#include "util/types.h"

namespace anchorloc {

// A registered image the frame has matches with.
struct TriangulationPartner {
  image_t image_id = kInvalidImageId;
  // point2D_idx1 indexes the frame's keypoints, point2D_idx2 the partner's.
  std::vector<FeatureMatch> matches;
  // false: the partner's keypoints are never linked to existing 3D points
  // (used for reference images, whose tracks should stay as they were);
  // they may still join new points.
  bool may_link_existing = true;
};

struct FrameTriangulationOptions {
  // Checks of new points: minimum triangulation angle (deg), maximum
  // reprojection error in every view (px), refinement.
  TriangulationOptions triangulation;
  // Largest reprojection error (px) at which a keypoint is linked to an
  // existing 3D point.
  double max_link_error_px = 4.0;
  // Link the partners' unmatched keypoints to the frame's 3D points.
  bool link_partner_keypoints = true;

  FrameTriangulationOptions() { triangulation.min_tri_angle_deg = 1.5; }
  bool Check() const;
};

struct FrameTriangulationSummary {
  size_t num_frame_links = 0;    // frame keypoints linked to existing points
  size_t num_partner_links = 0;  // partner keypoints linked to frame points
  size_t num_tracks = 0;         // candidate tracks of new points
  size_t num_new_points = 0;     // of which triangulated and kept
};

// Links and triangulates for the registered image `frame_id` (its pose set).
// Points for which `is_frozen_point` is true are never given observations in
// partners with may_link_existing false. New point ids are appended to
// *new_point_ids if given. Throws anchorloc::Error on out-of-range matches.
FrameTriangulationSummary TriangulateFrame(Reconstruction* reconstruction, image_t frame_id,
                                           const std::vector<TriangulationPartner>& partners,
                                           const FrameTriangulationOptions& options,
                                           std::vector<point3D_t>* new_point_ids = nullptr);

// True if the point's track holds an observation in the image.
bool TrackHasImage(const Point3D& point3D, image_t image_id);

// Mean pixel reprojection error of a point over its track (for Point3D::error).
double MeanReprojectionError(const Reconstruction& reconstruction, const Point3D& point3D);

}  // namespace anchorloc
