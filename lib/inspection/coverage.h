// How much of the part a video saw: the reference points grouped into
// surface patches on a map of the part (a ring unrolled to angle by height
// or radius, or a plane), each patch seen or not by the registered frames at
// a usable distance and angle, and the unseen areas as connected regions.
#pragma once

#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "scene/reconstruction.h"

namespace anchorloc {

// The map the part is unrolled onto.
enum class CoverageMap {
  kRing,   // a part around an axis: walls by angle and height, end faces by angle and radius
  kPlane,  // the plane of the points' two main directions
};

struct CoverageOptions {
  CoverageMap map = CoverageMap::kPlane;
  // kRing: the part's axis (direction, any length) and a point on it (model
  // units). Angles are counted from the model's x axis (its y axis if the
  // ring's axis is near x) projected onto the plane across the axis,
  // anticlockwise about it.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();
  // A patch's side (model units); 0: 1/40 of the points' extent (the largest
  // side of their bounding box, without the outer 1% on each axis).
  double patch_size = 0.0;
  // A patch is part of the surface with at least this many reference points.
  int min_patch_points = 3;
  // Points whose local plane (PCA of this many nearest points) gives their
  // normal.
  int num_normal_neighbors = 12;
  // A frame sees a point in its image, not occluded, within
  // max_distance_ratio times the reference's median viewing distance (the
  // distance from its images to the points they observe), and at most
  // max_angle_deg from its normal.
  double max_distance_ratio = 2.0;
  double max_angle_deg = 70.0;
  // Occluded: the points the frame observes within occlusion_radius_px of
  // the point's pixel are (their median) nearer than (1 - occlusion_margin)
  // times its depth.
  double occlusion_radius_px = 15.0;
  double occlusion_margin = 0.1;
  // A patch is seen when this share of its points is.
  double min_seen_fraction = 0.5;
  // kRing: a point is on an end face (its grid is angle by radius) when its
  // normal is within this angle (deg) of the axis; on a wall otherwise.
  double end_face_angle_deg = 45.0;
  bool Check() const;
};

// One sheet of the map: a wall (kRing, at one radius), an end face (kRing,
// at one height) or the plane, divided into cells; u is the angle (deg) on
// a ring, v the height or radius (model units).
struct CoveragePanel {
  std::string name;    // "wall r=100", "end z=80", "plane"
  bool wraps = false;  // u is an angle around the whole ring
  double u_min = 0.0;
  double u_step = 0.0;
  double v_min = 0.0;
  double v_step = 0.0;
  int num_u = 0;
  int num_v = 0;
  // The columns worth drawing: display_count of them from display_first
  // (around the ring if they pass num_u); on a ring part of which only an
  // arc was reconstructed, that arc.
  int display_first = 0;
  int display_count = 0;
  // Where the drawn columns start (panel units): an arc across angle 0
  // starts below it (-30 to 10 deg, not 330 to 370).
  double DisplayUStart() const;
  // The drawn column of cell column u (>= display_count: not drawn).
  int DisplayColumn(int u) const { return (u - display_first + num_u) % num_u; }
};

// A cell of a panel holding reference points.
struct CoveragePatch {
  int panel = 0;
  int u = 0;  // cell column and row
  int v = 0;
  std::vector<point3D_t> points;
  int num_seen = 0;  // of its points
  bool seen = false;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int region = -1;  // the unseen region it belongs to, or -1
};

// Unseen patches connected on their panel (4-neighbours; around the ring on
// a wall or end face).
struct UnseenRegion {
  int panel = 0;
  std::vector<size_t> patches;  // indices into Coverage::patches
  double u_min = 0.0;           // extent (panel units)
  double u_max = 0.0;
  double v_min = 0.0;
  double v_max = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

struct Coverage {
  std::vector<CoveragePanel> panels;
  std::vector<CoveragePatch> patches;  // those with min_patch_points points
  std::vector<UnseenRegion> unseen;    // largest first
  double patch_size = 0.0;             // used (model units)
  double max_distance = 0.0;           // used (model units)
  // The map's 2D basis, for top views: on a ring the axis point and the angle
  // basis across the axis (RingBasis), on a plane the points' mean and two
  // main directions.
  Eigen::Vector3d map_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d map_e1 = Eigen::Vector3d::UnitX();
  Eigen::Vector3d map_e2 = Eigen::Vector3d::UnitY();
  size_t num_points = 0;       // reference points in the patches
  size_t num_points_seen = 0;  // of those
  // Seen patches over patches.
  double Fraction() const;
  // An unseen region's patches over all patches: its share of the part.
  double Share(const UnseenRegion& region) const;
};

// The ring's angle basis: unit e1 (angle 0) and e2 (90 deg) across `axis`.
void RingBasis(const Eigen::Vector3d& axis, Eigen::Vector3d* e1, Eigen::Vector3d* e2);

// The coverage of `reference_points` (ids in `model`, whose cameras are the
// reference's images) by the registered `frames` (image ids in `model`).
// Normals come from the reference points alone, oriented towards the images
// that observe them. Throws anchorloc::Error if fewer than
// num_normal_neighbors + 1 points are given.
Coverage ComputeCoverage(const Reconstruction& model,
                         const std::vector<point3D_t>& reference_points,
                         const std::unordered_set<image_t>& reference_images,
                         const std::vector<image_t>& frames, const CoverageOptions& options);

}  // namespace anchorloc
