#include "inspection/coverage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <tuple>

#include <Eigen/Dense>

#include "estimators/plane_estimator.h"
#include "geometry/point_kd_tree.h"
#include "geometry/rigid3.h"
#include "inspection/image_projection.h"
#include "util/error.h"
#include "util/option_check.h"
#include "util/string.h"

namespace anchorloc {

bool CoverageOptions::Check() const {
  CHECK_OPTION(axis.allFinite() && axis.norm() > 0.0, axis, "be a finite non-zero direction");
  CHECK_OPTION(axis_point.allFinite(), axis_point, "be finite");
  CHECK_OPTION_GE(patch_size, 0.0);
  CHECK_OPTION_GE(min_patch_points, 1);
  CHECK_OPTION_GE(num_normal_neighbors, 3);
  CHECK_OPTION_GT(max_distance_ratio, 0.0);
  CHECK_OPTION_GT(max_angle_deg, 0.0);
  CHECK_OPTION_LE(max_angle_deg, 90.0);
  CHECK_OPTION_GT(occlusion_radius_px, 0.0);
  CHECK_OPTION_GE(occlusion_margin, 0.0);
  CHECK_OPTION_LT(occlusion_margin, 1.0);
  CHECK_OPTION_GT(min_seen_fraction, 0.0);
  CHECK_OPTION_LE(min_seen_fraction, 1.0);
  CHECK_OPTION_GT(end_face_angle_deg, 0.0);
  CHECK_OPTION_LT(end_face_angle_deg, 90.0);
  return true;
}

void RingBasis(const Eigen::Vector3d& axis, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  const Eigen::Vector3d a = axis.normalized();
  const Eigen::Vector3d zero =
      std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *e1 = (zero - zero.dot(a) * a).normalized();
  *e2 = a.cross(*e1);
}

double CoveragePanel::DisplayUStart() const {
  const double start = u_min + display_first * u_step;
  const bool across_zero = wraps && start + display_count * u_step > 360.0 && start >= 180.0;
  return across_zero ? start - 360.0 : start;
}

double Coverage::Fraction() const {
  if (patches.empty()) return 0.0;
  const size_t num_seen = std::count_if(patches.begin(), patches.end(),
                                        [](const CoveragePatch& patch) { return patch.seen; });
  return static_cast<double>(num_seen) / patches.size();
}

double Coverage::Share(const UnseenRegion& region) const {
  return patches.empty() ? 0.0 : static_cast<double>(region.patches.size()) / patches.size();
}

namespace {

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// The unit normal of each point's local plane (FitPlane over its nearest
// points), facing the images observing it; where the neighbours lie on a
// line, the direction towards those images.
std::vector<Eigen::Vector3d> PointNormals(const Reconstruction& model,
                                          const std::vector<point3D_t>& ids,
                                          const std::vector<Eigen::Vector3d>& points,
                                          const std::unordered_set<image_t>& reference_images,
                                          const PointKdTree& tree, int num_neighbors) {
  std::vector<Eigen::Vector3d> normals(points.size());
  std::vector<size_t> indices(num_neighbors);
  std::vector<double> squared_distances(num_neighbors);
  std::vector<Eigen::Vector3d> neighbors;
  for (size_t i = 0; i < points.size(); ++i) {
    const size_t found =
        tree.knnSearch(points[i].data(), num_neighbors, indices.data(), squared_distances.data());
    neighbors.clear();
    for (size_t k = 0; k < found; ++k) neighbors.push_back(points[indices[k]]);
    Eigen::Vector3d towards_cameras = Eigen::Vector3d::Zero();
    for (const TrackElement& element : model.GetPoint3D(ids[i]).track) {
      if (reference_images.count(element.image_id) == 0) continue;
      towards_cameras +=
          (ProjectionCenter(model.GetImage(element.image_id).cam_from_world) - points[i])
              .normalized();
    }
    const std::optional<Plane> plane = FitPlane(neighbors);
    if (!plane) {
      normals[i] =
          towards_cameras.norm() > 0.0 ? towards_cameras.normalized() : Eigen::Vector3d::UnitZ();
      continue;
    }
    normals[i] = plane->normal.dot(towards_cameras) < 0.0 ? -plane->normal : plane->normal;
  }
  return normals;
}

// The points' extent: the largest side of their bounding box without the
// outer 1% on each axis.
double RobustExtent(const std::vector<Eigen::Vector3d>& points) {
  double extent = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> values(points.size());
    for (size_t i = 0; i < points.size(); ++i) values[i] = points[i](axis);
    std::sort(values.begin(), values.end());
    const size_t low = values.size() / 100;
    extent = std::max(extent, values[values.size() - 1 - low] - values[low]);
  }
  return extent;
}

// Splits points into sheets by one coordinate: a histogram of `bin` wide
// bins, the bins holding at least 2% of the fullest (and `min_count`) are
// occupied, and runs of occupied bins (one empty bin bridged) are the
// sheets; points in the other bins are noise between sheets, in none.
std::vector<std::vector<size_t>> SplitIntoSheets(const std::vector<size_t>& indices,
                                                 const std::vector<double>& values, double bin,
                                                 int min_count) {
  std::vector<std::vector<size_t>> sheets;
  if (indices.empty()) return sheets;
  double low = values[indices[0]];
  for (const size_t i : indices) low = std::min(low, values[i]);
  std::map<long, std::vector<size_t>> bins;
  for (const size_t i : indices) bins[static_cast<long>((values[i] - low) / bin)].push_back(i);
  size_t fullest = 0;
  for (const auto& [key, members] : bins) fullest = std::max(fullest, members.size());
  const size_t threshold = std::max<size_t>(min_count, static_cast<size_t>(0.02 * fullest));
  long previous = std::numeric_limits<long>::min();
  for (const auto& [key, members] : bins) {
    if (members.size() < threshold) continue;
    if (previous == std::numeric_limits<long>::min() || key - previous > 2) sheets.emplace_back();
    sheets.back().insert(sheets.back().end(), members.begin(), members.end());
    previous = key;
  }
  return sheets;
}

// A point's place on the map: panel and (u, v) in the panel's units.
struct MapPlace {
  int panel = -1;
  double u = 0.0;
  double v = 0.0;
};

// One axis of a panel's grid: cells of `step` from `min`, over values from
// their 1st to their 99th percentile and a cell beyond either; values
// outside are stray points, off the map.
struct GridAxis {
  double min = 0.0;
  int count = 1;
  bool Contains(double value, double step) const {
    return value >= min && value < min + count * step;
  }
};

GridAxis RobustGridAxis(std::vector<double> values, double step) {
  std::sort(values.begin(), values.end());
  GridAxis axis;
  axis.min = values[values.size() / 100] - step;
  const double max = values[values.size() - 1 - values.size() / 100] + step;
  axis.count = std::max(1, static_cast<int>(std::ceil((max - axis.min) / step - 1e-9)));
  return axis;
}

// Sets a panel's v grid over its points' v (RobustGridAxis); the points
// outside it leave the panel.
void FitPanelRows(const std::vector<size_t>& members, double step, CoveragePanel* panel,
                  std::vector<MapPlace>* places) {
  std::vector<double> v;
  for (const size_t i : members) v.push_back((*places)[i].v);
  const GridAxis rows = RobustGridAxis(std::move(v), step);
  panel->v_min = rows.min;
  panel->v_step = step;
  panel->num_v = rows.count;
  for (const size_t i : members) {
    if (!rows.Contains((*places)[i].v, step)) (*places)[i].panel = -1;
  }
}

// kRing: walls (by radius) and end faces (by height), u the angle in deg
// from e1 towards e2 (RingBasis).
void MapRing(const std::vector<Eigen::Vector3d>& points,
             const std::vector<Eigen::Vector3d>& normals, const CoverageOptions& options,
             const Eigen::Vector3d& e1, const Eigen::Vector3d& e2, double patch_size,
             std::vector<CoveragePanel>* panels, std::vector<MapPlace>* places) {
  const Eigen::Vector3d axis = options.axis.normalized();
  std::vector<double> radius(points.size());
  std::vector<double> height(points.size());
  std::vector<size_t> walls;
  std::vector<size_t> ends;
  const double end_cos = std::cos(options.end_face_angle_deg * M_PI / 180.0);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d d = points[i] - options.axis_point;
    height[i] = d.dot(axis);
    const Eigen::Vector3d radial = d - height[i] * axis;
    radius[i] = radial.norm();
    double angle = std::atan2(radial.dot(e2), radial.dot(e1)) * 180.0 / M_PI;
    if (angle < 0.0) angle += 360.0;
    (*places)[i].u = angle;
    (std::abs(normals[i].dot(axis)) >= end_cos ? ends : walls).push_back(i);
  }
  const auto add_panels = [&](const std::vector<size_t>& members, bool end_face) {
    const std::vector<double>& across = end_face ? height : radius;  // what separates sheets
    for (const std::vector<size_t>& sheet :
         SplitIntoSheets(members, across, patch_size, options.min_patch_points)) {
      if (static_cast<int>(sheet.size()) < options.min_patch_points) continue;
      std::vector<double> sheet_radius;
      std::vector<double> sheet_across;
      for (const size_t i : sheet) {
        sheet_radius.push_back(radius[i]);
        sheet_across.push_back(across[i]);
        (*places)[i].panel = static_cast<int>(panels->size());
        (*places)[i].v = end_face ? radius[i] : height[i];
      }
      CoveragePanel panel;
      panel.name = StrCat(end_face ? "end z=" : "wall r=",
                          static_cast<long>(std::lround(Median(sheet_across))));
      panel.wraps = true;
      // Cells of patch_size along the arc at the sheet's median radius.
      const double arc_radius = std::max(Median(sheet_radius), patch_size);
      panel.num_u = std::max(1, static_cast<int>(std::ceil(2.0 * M_PI * arc_radius / patch_size)));
      panel.u_min = 0.0;
      panel.u_step = 360.0 / panel.num_u;
      FitPanelRows(sheet, patch_size, &panel, places);
      panels->push_back(panel);
    }
  };
  add_panels(walls, false);
  add_panels(ends, true);
}

// kPlane: the points' two main directions (e1, e2, about their mean).
void MapPlane(const std::vector<Eigen::Vector3d>& points, double patch_size,
              std::vector<CoveragePanel>* panels, std::vector<MapPlace>* places,
              Eigen::Vector3d* origin, Eigen::Vector3d* e1_out, Eigen::Vector3d* e2_out) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& point : points) mean += point;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& point : points)
    scatter += (point - mean) * (point - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  const Eigen::Vector3d e1 = solver.eigenvectors().col(2);
  const Eigen::Vector3d e2 = solver.eigenvectors().col(1);
  std::vector<size_t> members(points.size());
  std::iota(members.begin(), members.end(), 0);
  std::vector<double> u(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    (*places)[i] = {0, (points[i] - mean).dot(e1), (points[i] - mean).dot(e2)};
    u[i] = (*places)[i].u;
  }
  const GridAxis columns = RobustGridAxis(std::move(u), patch_size);
  CoveragePanel panel;
  panel.name = "plane";
  panel.u_min = columns.min;
  panel.u_step = patch_size;
  panel.num_u = columns.count;
  FitPanelRows(members, patch_size, &panel, places);
  for (MapPlace& place : *places) {
    if (!columns.Contains(place.u, patch_size)) place.panel = -1;
  }
  panels->push_back(panel);
  *origin = mean;
  *e1_out = e1;
  *e2_out = e2;
}

// The frames' view of each point: in the image, within reach and angle, not
// behind the surface the frame observes there.
std::vector<bool> SeenPoints(const Reconstruction& model,
                             const std::vector<Eigen::Vector3d>& points,
                             const std::vector<Eigen::Vector3d>& normals, const PointKdTree& tree,
                             const std::vector<image_t>& frames, double max_distance,
                             const CoverageOptions& options) {
  std::vector<bool> seen(points.size(), false);
  const double min_cos = std::cos(options.max_angle_deg * M_PI / 180.0);
  const double cell = options.occlusion_radius_px;
  std::vector<std::pair<size_t, double>> matches;
  for (const image_t frame : frames) {
    const Image& image = model.GetImage(frame);
    const Camera& camera = model.GetCamera(image.camera_id);
    const Rigid3d& cam_from_world = image.cam_from_world;
    const Eigen::Vector3d center = ProjectionCenter(cam_from_world);
    // Past the widest ray through the image border a lens model may fold
    // back into the image: such points are outside the view.
    double max_ray = 0.0;
    for (const double x : {0.0, 0.5, 1.0}) {
      for (const double y : {0.0, 0.5, 1.0}) {
        max_ray = std::max(
            max_ray,
            camera.CamFromImg(Eigen::Vector2d(x * camera.width, y * camera.height)).norm());
      }
    }
    // The depths of what the frame observes, bucketed by pixel.
    std::map<std::pair<int, int>, std::vector<double>> observed;
    for (const Point2D& point2D : image.points2D) {
      if (point2D.point3D_id == kInvalidPoint3DId) continue;
      const double depth = (cam_from_world * model.GetPoint3D(point2D.point3D_id).xyz).z();
      observed[{static_cast<int>(point2D.xy.x() / cell), static_cast<int>(point2D.xy.y() / cell)}]
          .push_back(depth);
    }
    matches.clear();
    tree.radiusSearch(center.data(), max_distance * max_distance, matches,
                      nanoflann::SearchParams(32, 0.0, false));
    for (const auto& [i, squared_distance] : matches) {
      if (seen[i]) continue;
      const Eigen::Vector3d to_camera = (center - points[i]).normalized();
      if (normals[i].dot(to_camera) < min_cos) continue;
      const Eigen::Vector3d in_cam = cam_from_world * points[i];
      if (in_cam.z() <= 0.0 || in_cam.head<2>().norm() / in_cam.z() > 1.01 * max_ray) continue;
      const std::optional<Eigen::Vector2d> pixel =
          ProjectIntoImage(camera, cam_from_world, points[i]);
      if (!pixel) continue;
      std::vector<double> nearby;
      const int cu = static_cast<int>(pixel->x() / cell);
      const int cv = static_cast<int>(pixel->y() / cell);
      for (int du = -1; du <= 1; ++du) {
        for (int dv = -1; dv <= 1; ++dv) {
          const auto it = observed.find({cu + du, cv + dv});
          if (it != observed.end())
            nearby.insert(nearby.end(), it->second.begin(), it->second.end());
        }
      }
      if (!nearby.empty() && Median(nearby) < (1.0 - options.occlusion_margin) * in_cam.z())
        continue;
      seen[i] = true;
    }
  }
  return seen;
}

// The columns worth drawing: on a ring, the shortest arc holding every
// patch (the widest empty arc left out), with a column either side.
void SetDisplayWindows(const std::vector<CoveragePatch>& patches,
                       std::vector<CoveragePanel>* panels) {
  for (int k = 0; k < static_cast<int>(panels->size()); ++k) {
    CoveragePanel& panel = (*panels)[k];
    panel.display_first = 0;
    panel.display_count = panel.num_u;
    if (!panel.wraps) continue;
    std::vector<bool> occupied(panel.num_u, false);
    for (const CoveragePatch& patch : patches) {
      if (patch.panel == k) occupied[patch.u] = true;
    }
    int best_gap = 0;
    int gap_end = 0;  // the first occupied column after the widest gap
    for (int start = 0; start < panel.num_u; ++start) {
      if (occupied[start]) continue;
      int length = 0;
      while (length < panel.num_u && !occupied[(start + length) % panel.num_u]) ++length;
      if (length > best_gap) {
        best_gap = length;
        gap_end = (start + length) % panel.num_u;
      }
    }
    if (best_gap <= 2 || best_gap >= panel.num_u) continue;
    panel.display_first = (gap_end - 1 + panel.num_u) % panel.num_u;
    panel.display_count = panel.num_u - best_gap + 2;
  }
}

// Connected unseen patches, largest first.
std::vector<UnseenRegion> UnseenRegions(const std::vector<CoveragePanel>& panels,
                                        std::vector<CoveragePatch>* patches) {
  std::map<std::tuple<int, int, int>, size_t> by_cell;
  for (size_t k = 0; k < patches->size(); ++k) {
    const CoveragePatch& patch = (*patches)[k];
    if (!patch.seen) by_cell[{patch.panel, patch.u, patch.v}] = k;
  }
  std::vector<UnseenRegion> regions;
  for (size_t start = 0; start < patches->size(); ++start) {
    if ((*patches)[start].seen || (*patches)[start].region >= 0) continue;
    UnseenRegion region;
    region.panel = (*patches)[start].panel;
    const CoveragePanel& panel = panels[region.panel];
    std::queue<size_t> queue;
    queue.push(start);
    (*patches)[start].region = static_cast<int>(regions.size());
    while (!queue.empty()) {
      const size_t k = queue.front();
      queue.pop();
      region.patches.push_back(k);
      const CoveragePatch& patch = (*patches)[k];
      for (const auto& [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        int u = patch.u + du;
        if (panel.wraps) u = (u + panel.num_u) % panel.num_u;
        const auto it = by_cell.find({patch.panel, u, patch.v + dv});
        if (it == by_cell.end() || (*patches)[it->second].region >= 0) continue;
        (*patches)[it->second].region = static_cast<int>(regions.size());
        queue.push(it->second);
      }
    }
    // Extent: on a ring, the shortest arc holding every cell.
    std::vector<int> columns;
    double v_min = std::numeric_limits<double>::max();
    double v_max = std::numeric_limits<double>::lowest();
    size_t num_points = 0;
    for (const size_t k : region.patches) {
      const CoveragePatch& patch = (*patches)[k];
      columns.push_back(patch.u);
      v_min = std::min(v_min, panel.v_min + patch.v * panel.v_step);
      v_max = std::max(v_max, panel.v_min + (patch.v + 1) * panel.v_step);
      region.centroid += patch.centroid * patch.points.size();
      num_points += patch.points.size();
    }
    region.centroid /= static_cast<double>(num_points);
    std::sort(columns.begin(), columns.end());
    columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
    int first = columns.front();
    int last = columns.back();
    if (panel.wraps) {
      // The widest gap between occupied columns (around the ring) is outside.
      int gap = columns.front() + panel.num_u - columns.back();
      for (size_t c = 1; c < columns.size(); ++c) {
        if (columns[c] - columns[c - 1] > gap) {
          gap = columns[c] - columns[c - 1];
          first = columns[c];
          last = columns[c - 1] + panel.num_u;
        }
      }
    }
    region.u_min = panel.u_min + first * panel.u_step;
    region.u_max = panel.u_min + (last + 1) * panel.u_step;
    if (panel.wraps && region.u_max > 360.0) {  // -30 to 10 deg, not 330 to 370
      region.u_min -= 360.0;
      region.u_max -= 360.0;
    }
    region.v_min = v_min;
    region.v_max = v_max;
    regions.push_back(std::move(region));
  }
  std::vector<size_t> order(regions.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return regions[a].patches.size() > regions[b].patches.size();
  });
  std::vector<UnseenRegion> sorted;
  std::vector<int> new_index(regions.size());
  for (const size_t k : order) {
    new_index[k] = static_cast<int>(sorted.size());
    sorted.push_back(std::move(regions[k]));
  }
  for (CoveragePatch& patch : *patches) {
    if (patch.region >= 0) patch.region = new_index[patch.region];
  }
  return sorted;
}

}  // namespace

Coverage ComputeCoverage(const Reconstruction& model,
                         const std::vector<point3D_t>& reference_points,
                         const std::unordered_set<image_t>& reference_images,
                         const std::vector<image_t>& frames, const CoverageOptions& options) {
  ThrowIfInvalid(options, "CoverageOptions");
  if (reference_points.size() <= static_cast<size_t>(options.num_normal_neighbors)) {
    ThrowError("coverage: ", reference_points.size(), " reference points; at least ",
               options.num_normal_neighbors + 1, " are needed for their normals");
  }
  std::vector<Eigen::Vector3d> points;
  points.reserve(reference_points.size());
  for (const point3D_t id : reference_points) points.push_back(model.GetPoint3D(id).xyz);
  PointCloudAdaptor cloud{&points};
  PointKdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));  // built here
  const std::vector<Eigen::Vector3d> normals = PointNormals(
      model, reference_points, points, reference_images, tree, options.num_normal_neighbors);

  Coverage coverage;
  coverage.patch_size = options.patch_size > 0.0 ? options.patch_size : RobustExtent(points) / 40.0;
  if (!(coverage.patch_size > 0.0)) ThrowError("coverage: the reference points have no extent");
  std::vector<double> viewing_distances;
  for (size_t i = 0; i < points.size(); ++i) {
    for (const TrackElement& element : model.GetPoint3D(reference_points[i]).track) {
      if (reference_images.count(element.image_id) == 0) continue;
      viewing_distances.push_back(
          (ProjectionCenter(model.GetImage(element.image_id).cam_from_world) - points[i]).norm());
    }
  }
  if (viewing_distances.empty()) {
    ThrowError("coverage: no reference image observes the reference points");
  }
  coverage.max_distance = options.max_distance_ratio * Median(viewing_distances);

  std::vector<MapPlace> places(points.size());
  if (options.map == CoverageMap::kRing) {
    coverage.map_origin = options.axis_point;
    RingBasis(options.axis, &coverage.map_e1, &coverage.map_e2);
    MapRing(points, normals, options, coverage.map_e1, coverage.map_e2, coverage.patch_size,
            &coverage.panels, &places);
  } else {
    MapPlane(points, coverage.patch_size, &coverage.panels, &places, &coverage.map_origin,
             &coverage.map_e1, &coverage.map_e2);
  }

  const std::vector<bool> seen =
      SeenPoints(model, points, normals, tree, frames, coverage.max_distance, options);
  std::map<std::tuple<int, int, int>, std::vector<size_t>> cells;
  for (size_t i = 0; i < points.size(); ++i) {
    if (places[i].panel < 0) continue;
    const CoveragePanel& panel = coverage.panels[places[i].panel];
    const int u =
        std::clamp(static_cast<int>(std::floor((places[i].u - panel.u_min) / panel.u_step)), 0,
                   panel.num_u - 1);
    const int v =
        std::clamp(static_cast<int>(std::floor((places[i].v - panel.v_min) / panel.v_step)), 0,
                   panel.num_v - 1);
    cells[{places[i].panel, u, v}].push_back(i);
  }
  for (const auto& [cell, members] : cells) {
    if (static_cast<int>(members.size()) < options.min_patch_points) continue;
    CoveragePatch patch;
    std::tie(patch.panel, patch.u, patch.v) = cell;
    for (const size_t i : members) {
      patch.points.push_back(reference_points[i]);
      patch.centroid += points[i];
      if (seen[i]) ++patch.num_seen;
    }
    patch.centroid /= static_cast<double>(members.size());
    patch.seen = patch.num_seen >= options.min_seen_fraction * members.size();
    coverage.num_points += members.size();
    coverage.num_points_seen += patch.num_seen;
    coverage.patches.push_back(std::move(patch));
  }
  SetDisplayWindows(coverage.patches, &coverage.panels);
  coverage.unseen = UnseenRegions(coverage.panels, &coverage.patches);
  return coverage;
}

}  // namespace anchorloc
