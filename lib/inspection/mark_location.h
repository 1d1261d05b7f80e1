// Where a defect marked in registered frames lies on the part: the viewing
// ray of each mark met with a plane fitted (LO-RANSAC) to the model points
// around it, or a quadratic patch over that plane, the marks of one label combined with their rays,
// the uncertainty from the fit and the frame's pose covariance, and the reference images that see
// the spot best.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "scene/reconstruction.h"

namespace anchorloc {

struct MarkLocationOptions {
  // Model points whose projection lies within this radius of the mark (px)
  // are the surface around it.
  double search_radius_px = 30.0;
  // Surface points: at least this many (fewer: the mark is not located) and
  // at most this many, nearest in the image first.
  int min_surface_points = 5;
  int max_surface_points = 40;
  // The plane is found (LO-RANSAC) among this many surface points nearest
  // the mark, then takes every other within reach: a surface local to it.
  int num_local_points = 12;
  // Plane inliers lie within this share of the mark's depth of the plane.
  double plane_max_error_depth_ratio = 0.01;
  // With at least this many plane inliers, a quadratic patch (height over
  // the plane) is fitted to them and met by the ray instead: curved parts.
  int min_patch_points = 10;
  // How precisely a mark is placed (px, 1 sigma): the weight of its ray.
  double mark_sigma_px = 1.0;
  // A label whose marks' rays span at least this angle (deg) is
  // triangulated; a mark whose surface point lies beyond `consistency_sigmas`
  // (its sigma and the triangulation's) from it is left out as inconsistent.
  double min_triangulation_angle_deg = 3.0;
  double consistency_sigmas = 4.0;
  // Reference views listed for each label.
  int num_views = 3;
  // A view must see the spot at most this far from the surface normal (deg),
  // at least this share of its surface points, and show it at least
  // view_border_fraction of its width and height inside its border (4%:
  // a spot at the very edge is no view of it; a percent under
  // synthesize_inspection's 5% for the best view, as the estimated spot's
  // pixel errs by a few).
  double max_view_angle_deg = 80.0;
  double min_view_visibility = 0.05;
  double view_border_fraction = 0.04;
  bool Check() const;
};

// One line of a mark list: "frame x y [label]".
struct Mark {
  size_t line = 0;                                  // in the list, from 1
  std::string frame;                                // image name in the model
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // COLMAP convention
  std::string label;                                // "line_N" when the line names none
};

// A mark list and the lines it could not read ("file:N: why").
struct MarkList {
  std::vector<Mark> marks;
  std::vector<std::string> errors;
};

// Reads a mark list; '#' lines and blank lines aside. Throws anchorloc::Error
// naming the file if it cannot be read; a malformed line is an error of the
// list, the others are read.
MarkList ReadMarkList(const std::filesystem::path& path);

// A mark placed on the surface, or why not.
struct LocatedMark {
  Mark mark;
  bool located = false;
  std::string error;  // why not located
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // the fitted plane's, facing the camera
  double sigma = 0.0;             // model units, 1 sigma: the fit's and the pose's
  size_t num_surface_points = 0;  // plane inliers
  std::vector<point3D_t> surface_points;
  // For the label's combination: the camera centre and ray (set whenever
  // the frame is registered and the pixel in the image, located or not),
  // the ray's angular sigma (rad), and the surface fit's sigma along the
  // normal.
  bool has_ray = false;
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();
  double ray_angle_sigma = 0.0;
  double ray_sigma = 0.0;  // lateral, at the spot (model units)
  double plane_sigma = 0.0;
  double pose_variance = 0.0;  // of the point, from the pose's covariance
};

// Locates one mark in `model` (its frame registered there).
LocatedMark LocateMark(const Reconstruction& model, const Mark& mark,
                       const MarkLocationOptions& options);

// A reference image that sees a spot: where, at what angle to the surface
// normal (deg) and distance (model units), and the share of the spot's
// surface points it observes.
struct SpotView {
  image_t image_id = kInvalidImageId;
  std::string name;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double angle_deg = 0.0;
  double distance = 0.0;
  double visibility = 0.0;
  double score = 0.0;  // cos(angle) / distance: the surface's pixels per unit
};

// A label's spot: its marks combined, and its best reference views.
struct LocatedLabel {
  std::string label;
  std::vector<size_t> marks;         // indices of the marks whose surface points it uses
  std::vector<size_t> inconsistent;  // located marks left out, far from its triangulation
  bool triangulated = false;         // its rays span min_triangulation_angle_deg
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double sigma = 0.0;
  std::vector<SpotView> views;
};

// Every label's spot: the point minimising the squared distances to its
// marks' rays and tangent planes (each over its variance), so one mark gives
// the ray's meeting with the surface and several also triangulate. Of three
// or more rays, one beyond consistency_sigmas of the rays-only triangulation
// is dropped (again while one is); marks whose ray was dropped or whose
// surface point lies beyond consistency_sigmas from it are left out, and the
// triangulation alone places a label none of whose marks met a surface;
// labels with neither are not listed. Then the
// `options.num_views` reference images (those in `reference_images`) that
// see it best: in the image, within max_view_angle_deg of the normal,
// observing min_view_visibility of its surface points, ranked by score.
std::vector<LocatedLabel> CombineLabels(const Reconstruction& model,
                                        const std::vector<LocatedMark>& marks,
                                        const std::unordered_set<image_t>& reference_images,
                                        const MarkLocationOptions& options);

}  // namespace anchorloc
