#include "inspection/mark_location.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include <Eigen/Dense>

#include "estimators/plane_estimator.h"
#include "geometry/convex_hull.h"
#include "geometry/rigid3.h"
#include "inspection/image_projection.h"
#include "util/error.h"
#include "util/option_check.h"
#include "util/string.h"

namespace anchorloc {

bool MarkLocationOptions::Check() const {
  CHECK_OPTION_GT(search_radius_px, 0.0);
  CHECK_OPTION_GE(min_surface_points, 3);
  CHECK_OPTION_GE(max_surface_points, min_surface_points);
  CHECK_OPTION_GE(num_local_points, 3);
  CHECK_OPTION_GT(plane_max_error_depth_ratio, 0.0);
  CHECK_OPTION_GE(min_patch_points, 6);
  CHECK_OPTION_GT(mark_sigma_px, 0.0);
  CHECK_OPTION_GT(min_triangulation_angle_deg, 0.0);
  CHECK_OPTION_GT(consistency_sigmas, 0.0);
  CHECK_OPTION_GE(num_views, 1);
  CHECK_OPTION_GT(max_view_angle_deg, 0.0);
  CHECK_OPTION_LT(max_view_angle_deg, 90.0);
  CHECK_OPTION_GE(min_view_visibility, 0.0);
  CHECK_OPTION_LE(min_view_visibility, 1.0);
  CHECK_OPTION_GE(view_border_fraction, 0.0);
  CHECK_OPTION_LT(view_border_fraction, 0.5);
  return true;
}

MarkList ReadMarkList(const std::filesystem::path& path) {
  std::ifstream file(path);
  if (!file) ThrowError(path.string(), ": cannot open the mark list");
  MarkList list;
  std::string text;
  for (size_t line = 1; std::getline(file, text); ++line) {
    const std::vector<std::string> fields = SplitWhitespace(text);
    if (fields.empty() || fields[0][0] == '#') continue;
    const auto error = [&](const std::string& why) {
      list.errors.push_back(StrCat(path.string(), ":", line, ": ", why));
    };
    if (fields.size() < 3 || fields.size() > 4) {
      error(StrCat("expected 'frame x y [label]', got ", fields.size(), " fields"));
      continue;
    }
    Mark mark;
    mark.line = line;
    mark.frame = fields[0];
    char* end = nullptr;
    mark.pixel.x() = std::strtod(fields[1].c_str(), &end);
    const bool x_ok = *end == '\0' && std::isfinite(mark.pixel.x());
    mark.pixel.y() = std::strtod(fields[2].c_str(), &end);
    if (!x_ok || *end != '\0' || !std::isfinite(mark.pixel.y())) {
      error(StrCat("x and y must be numbers (pixels), got '", fields[1], "' '", fields[2], "'"));
      continue;
    }
    mark.label = fields.size() == 4 ? fields[3] : StrCat("line_", line);
    list.marks.push_back(mark);
  }
  return list;
}

namespace {

// The pose moved by a small left perturbation: rotation vector (rad) and
// translation (model units) applied to cam_from_world.
Rigid3d Perturbed(const Rigid3d& cam_from_world, const Eigen::Matrix<double, 6, 1>& delta) {
  const Eigen::Vector3d omega = delta.head<3>();
  const double angle = omega.norm();
  const Eigen::Quaterniond rotation =
      angle > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega / angle))
                  : Eigen::Quaterniond::Identity();
  return Rigid3d((rotation * cam_from_world.rotation).normalized(),
                 rotation * cam_from_world.translation + delta.tail<3>());
}

// The covariance of the frame's pose (left perturbation, 6x6) from its
// correspondences with the model: sigma^2 (J^T J)^-1, sigma the residual's
// RMS (Hartley & Zisserman, "Multiple View Geometry", 2nd ed., sec. 5.2).
// nullopt for fewer than 4 correspondences.
std::optional<Eigen::Matrix<double, 6, 6>> PoseCovariance(const Reconstruction& model,
                                                          const Image& image) {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
  for (const Point2D& point2D : image.points2D) {
    if (!point2D.HasPoint3D() || !model.ExistsPoint3D(point2D.point3D_id)) continue;
    pixels.push_back(point2D.xy);
    points.push_back(model.GetPoint3D(point2D.point3D_id).xyz);
  }
  if (points.size() < 4) return std::nullopt;
  const Camera& camera = model.GetCamera(image.camera_id);
  const auto residuals = [&](const Rigid3d& cam_from_world) {
    Eigen::VectorXd r(2 * points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d in_cam = cam_from_world * points[i];
      const Eigen::Vector2d projected =
          in_cam.z() > 0.0 ? camera.ImgFromCam(in_cam) : Eigen::Vector2d(1e6, 1e6);
      r.segment<2>(2 * i) = projected - pixels[i];
    }
    return r;
  };
  const Eigen::VectorXd r0 = residuals(image.cam_from_world);
  Eigen::MatrixXd jacobian(r0.size(), 6);
  constexpr double kStep = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
    delta(k) = kStep;
    const Eigen::VectorXd plus = residuals(Perturbed(image.cam_from_world, delta));
    delta(k) = -kStep;
    const Eigen::VectorXd minus = residuals(Perturbed(image.cam_from_world, delta));
    jacobian.col(k) = (plus - minus) / (2.0 * kStep);
  }
  const double variance =
      r0.squaredNorm() / static_cast<double>(std::max<Eigen::Index>(1, r0.size() - 6));
  const Eigen::Matrix<double, 6, 6> information = jacobian.transpose() * jacobian;
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(information);
  if (!lu.isInvertible()) return std::nullopt;
  return Eigen::Matrix<double, 6, 6>(variance * lu.inverse());
}

// True if the image observes the point (its track holds the image).
bool Observes(const Point3D& point, image_t image_id) {
  return std::any_of(point.track.begin(), point.track.end(),
                     [&](const TrackElement& element) { return element.image_id == image_id; });
}

// The angle between two unit vectors (deg).
double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180.0 / M_PI;
}

// Adds a mark's ray to normal equations H X = b of sum |(I - r r^T)(X - c)|^2
// / s^2, s its lateral sigma at `distance` along it.
void AddRay(const LocatedMark& mark, double distance, Eigen::Matrix3d* information,
            Eigen::Vector3d* weighted) {
  const double sigma = distance * mark.ray_angle_sigma;
  const Eigen::Matrix3d across =
      (Eigen::Matrix3d::Identity() - mark.ray * mark.ray.transpose()) / (sigma * sigma);
  *information += across;
  *weighted += across * mark.eye;
}

// The ray through `pixel` from the camera, in world coordinates.
void WorldRay(const Camera& camera, const Rigid3d& cam_from_world, const Eigen::Vector2d& pixel,
              Eigen::Vector3d* eye, Eigen::Vector3d* ray) {
  *eye = ProjectionCenter(cam_from_world);
  *ray = (cam_from_world.rotation.conjugate() * camera.CamRayFromImg(pixel)).normalized();
}

// A quadratic patch: height h(u, v) = c0 + c1 u + c2 v + c3 u^2 + c4 uv +
// c5 v^2 over a plane, (u, v) in-plane coordinates about `origin`.
struct Patch {
  Eigen::Vector3d origin, u_axis, v_axis, normal;
  Eigen::Matrix<double, 6, 1> c;

  Eigen::Vector3d Local(const Eigen::Vector3d& point) const {
    const Eigen::Vector3d d = point - origin;
    return Eigen::Vector3d(u_axis.dot(d), v_axis.dot(d), normal.dot(d));
  }
  double Surface(double u, double v) const {
    return c(0) + c(1) * u + c(2) * v + c(3) * u * u + c(4) * u * v + c(5) * v * v;
  }
  // Signed distance along the normal from the patch (small slopes).
  double Height(const Eigen::Vector3d& point) const {
    const Eigen::Vector3d local = Local(point);
    return local.z() - Surface(local.x(), local.y());
  }
  Eigen::Vector3d Normal(const Eigen::Vector3d& point) const {
    const Eigen::Vector3d local = Local(point);
    const double du = c(1) + 2.0 * c(3) * local.x() + c(4) * local.y();
    const double dv = c(2) + c(4) * local.x() + 2.0 * c(5) * local.y();
    return (normal - du * u_axis - dv * v_axis).normalized();
  }
  // The ray parameter where the ray meets the patch, by Newton's method from
  // t0 (its meeting with the plane); nullopt if it does not settle near t0.
  std::optional<double> Intersect(const Eigen::Vector3d& eye, const Eigen::Vector3d& ray,
                                  double t0) const {
    double t = t0;
    for (int iteration = 0; iteration < 20; ++iteration) {
      const double f = Height(eye + t * ray);
      const double step = 1e-6 * std::max(1.0, t0);
      const double slope = (Height(eye + (t + step) * ray) - f) / step;
      if (!(std::abs(slope) > 1e-9)) return std::nullopt;
      const double next = t - f / slope;
      if (std::abs(next - t) < 1e-9 * std::max(1.0, t0)) {
        t = next;
        return std::abs(t - t0) <= 0.2 * t0 ? std::optional<double>(t) : std::nullopt;
      }
      t = next;
    }
    return std::nullopt;
  }
};

// Least-squares quadratic patch over `plane` through `points` (at least 6).
std::optional<Patch> FitPatch(const std::vector<Eigen::Vector3d>& points, const Plane& plane) {
  if (points.size() < 6) return std::nullopt;
  Patch patch;
  patch.normal = plane.normal;
  patch.origin = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& point : points) patch.origin += point;
  patch.origin /= static_cast<double>(points.size());
  patch.origin -= plane.normal * plane.SignedDistance(patch.origin);
  patch.u_axis = plane.normal.unitOrthogonal();
  patch.v_axis = plane.normal.cross(patch.u_axis);
  Eigen::MatrixXd design(points.size(), 6);
  Eigen::VectorXd heights(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d local = patch.Local(points[i]);
    design.row(i) << 1.0, local.x(), local.y(), local.x() * local.x(), local.x() * local.y(),
        local.y() * local.y();
    heights(i) = local.z();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
  if (qr.rank() < 6) return std::nullopt;
  patch.c = qr.solve(heights);
  return patch;
}

// Where the ray meets the plane (its parameter), the plane facing it at
// least 5 degrees off edge-on; nullopt if not or behind the eye.
std::optional<double> MeetPlane(const Plane& plane, const Eigen::Vector3d& eye,
                                const Eigen::Vector3d& ray) {
  const double cosine = plane.normal.dot(ray);
  if (!(cosine < -std::cos(85.0 * M_PI / 180.0))) return std::nullopt;
  const double t = -plane.SignedDistance(eye) / cosine;
  if (!(t > 0.0)) return std::nullopt;
  return t;
}

// The convex hull of points on a plane, in its own coordinates.
struct PlaneHull {
  PlaneHull(const Plane& plane, const std::vector<Eigen::Vector3d>& points)
      : u_axis(plane.normal.unitOrthogonal()), v_axis(plane.normal.cross(u_axis)) {
    std::vector<Eigen::Vector2d> in_plane;
    for (const Eigen::Vector3d& point : points) in_plane.push_back(InPlane(point));
    hull = ConvexHull(std::move(in_plane));
  }
  Eigen::Vector2d InPlane(const Eigen::Vector3d& point) const {
    return Eigen::Vector2d(u_axis.dot(point), v_axis.dot(point));
  }
  // True if the point, projected on the plane, lies in the hull.
  bool Contains(const Eigen::Vector3d& point) const {
    return InConvexPolygon(hull, InPlane(point));
  }

  Eigen::Vector3d u_axis, v_axis;
  std::vector<Eigen::Vector2d> hull;
};

}  // namespace

LocatedMark LocateMark(const Reconstruction& model, const Mark& mark,
                       const MarkLocationOptions& options) {
  ThrowIfInvalid(options, "MarkLocationOptions");
  LocatedMark located;
  located.mark = mark;
  const auto fail = [&](const std::string& why) {
    located.error = why;
    return located;
  };
  const Image* image = model.FindImageWithName(mark.frame);
  if (image == nullptr)
    return fail(StrCat("frame ", mark.frame, " is not registered in the model"));
  const Camera& camera = model.GetCamera(image->camera_id);
  if (!InImage(camera, mark.pixel)) {
    return fail(StrCat("pixel (", mark.pixel.x(), ", ", mark.pixel.y(), ") is outside the ",
                       camera.width, " x ", camera.height, " image"));
  }

  WorldRay(camera, image->cam_from_world, mark.pixel, &located.eye, &located.ray);
  located.has_ray = true;
  located.ray_angle_sigma = options.mark_sigma_px / camera.MeanFocalLength();

  // The model points around the mark: first those the frame observes, then
  // the others, nearest in the image first.
  struct Candidate {
    bool observed;
    double distance_px;
    point3D_t id;
    double depth;
  };
  std::vector<Candidate> candidates;
  for (const point3D_t id : model.Point3DIds()) {
    const Point3D& point = model.GetPoint3D(id);
    const std::optional<Eigen::Vector2d> pixel =
        ProjectIntoImage(camera, image->cam_from_world, point.xyz);
    if (!pixel) continue;
    const double distance_px = (*pixel - mark.pixel).norm();
    if (!(distance_px <= options.search_radius_px)) continue;
    const double depth = (image->cam_from_world * point.xyz).z();
    candidates.push_back({Observes(point, image->image_id), distance_px, id, depth});
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.observed != b.observed ? a.observed : a.distance_px < b.distance_px;
  });
  if (candidates.size() > static_cast<size_t>(options.max_surface_points)) {
    candidates.resize(options.max_surface_points);
  }
  if (candidates.size() < static_cast<size_t>(options.min_surface_points)) {
    return fail(StrCat(candidates.size(), " model points within ", options.search_radius_px,
                       " px of the mark; ", options.min_surface_points, " needed"));
  }
  std::vector<double> depths;
  std::vector<Eigen::Vector3d> points;
  for (const Candidate& candidate : candidates) {
    depths.push_back(candidate.depth);
    points.push_back(model.GetPoint3D(candidate.id).xyz);
  }
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double depth = depths[depths.size() / 2];

  RANSACOptions ransac;
  ransac.max_error = options.plane_max_error_depth_ratio * depth;
  ransac.min_inlier_ratio = 0.25;
  ransac.confidence = 0.999;
  ransac.max_num_trials = 2000;
  const std::vector<Eigen::Vector3d> local(
      points.begin(), points.begin() + std::min<size_t>(points.size(), options.num_local_points));
  const std::optional<RobustPlane> fit = EstimatePlaneRobust(local, ransac);
  if (!fit) {
    return fail(StrCat("no plane fits 3 of the ", local.size(),
                       " model points nearest the mark within ", ransac.max_error));
  }
  // Every surface point within reach of the local plane, then the plane
  // refitted on them and its reach taken again.
  Plane plane = fit->plane;
  std::vector<size_t> inliers;
  for (int round = 0; round < 2; ++round) {
    inliers.clear();
    std::vector<Eigen::Vector3d> inlier_points;
    for (size_t i = 0; i < points.size(); ++i) {
      if (std::abs(plane.SignedDistance(points[i])) <= ransac.max_error) {
        inliers.push_back(i);
        inlier_points.push_back(points[i]);
      }
    }
    const std::optional<Plane> refit = FitPlane(inlier_points);
    if (!refit) break;
    plane = *refit;
  }
  if (inliers.size() < static_cast<size_t>(options.min_surface_points)) {
    return fail(StrCat(inliers.size(), " of the ", points.size(),
                       " model points around the mark lie on one plane (within ", ransac.max_error,
                       "); ", options.min_surface_points, " needed"));
  }
  for (const size_t i : inliers) located.surface_points.push_back(candidates[i].id);
  located.num_surface_points = inliers.size();

  if (plane.SignedDistance(located.eye) < 0.0) {
    plane.normal = -plane.normal;
    plane.offset = -plane.offset;
  }
  std::vector<Eigen::Vector3d> surface;
  for (const size_t i : inliers) surface.push_back(points[i]);
  const PlaneHull hull(plane, surface);
  std::optional<Patch> patch = inliers.size() >= static_cast<size_t>(options.min_patch_points)
                                   ? FitPatch(surface, plane)
                                   : std::nullopt;
  // The patch only where its three more unknowns pay for themselves
  // (Schwarz's BIC: n ln(RSS_patch / RSS_plane) + 3 ln n < 0); else its
  // curvature is the points' noise.
  if (patch) {
    double plane_rss = 0.0, patch_rss = 0.0;
    for (const Eigen::Vector3d& point : surface) {
      plane_rss += std::pow(plane.SignedDistance(point), 2);
      patch_rss += std::pow(patch->Height(point), 2);
    }
    const double n = static_cast<double>(surface.size());
    if (!(n * std::log(std::max(patch_rss, 1e-30 * plane_rss) / plane_rss) + 3.0 * std::log(n) <
          0.0)) {
      patch.reset();
    }
  }
  // The ray met with the patch, if it meets it inside the surface's points
  // (a quadratic bends away where no point holds it), else with the plane.
  const auto intersect = [&](const Eigen::Vector3d& eye,
                             const Eigen::Vector3d& ray) -> std::optional<Eigen::Vector3d> {
    const std::optional<double> t = MeetPlane(plane, eye, ray);
    if (!t) return std::nullopt;
    if (patch) {
      if (const std::optional<double> t_patch = patch->Intersect(eye, ray, *t)) {
        if (hull.Contains(eye + ray * *t_patch)) return eye + ray * *t_patch;
      }
    }
    return eye + ray * *t;
  };
  const std::optional<Eigen::Vector3d> point = intersect(located.eye, located.ray);
  if (!point) {
    return fail("the surface around the mark faces away from the frame or is seen edge-on");
  }
  located.point = *point;
  located.normal = patch ? patch->Normal(*point) : plane.normal;
  double residual_sum = 0.0;
  for (const Eigen::Vector3d& surface_point : surface) {
    residual_sum +=
        std::pow(patch ? patch->Height(surface_point) : plane.SignedDistance(surface_point), 2);
  }

  // Uncertainty: the plane's offset (its inliers' RMS over sqrt(n)) along
  // the ray, the mark's placement across it, and the pose's covariance
  // carried to the point.
  const double cosine = -located.normal.dot(located.ray);
  const double distance = (located.point - located.eye).norm();
  // The fit's RMS over the square root of the points beyond its unknowns.
  const double num_free = patch ? 6.0 : 3.0;
  const double num_points = static_cast<double>(located.num_surface_points);
  located.plane_sigma =
      std::sqrt(residual_sum / std::max(1.0, num_points - num_free)) / std::sqrt(num_points);
  located.plane_sigma = std::max(located.plane_sigma, 1e-9 * depth);
  located.ray_sigma = distance * located.ray_angle_sigma;
  if (const auto covariance = PoseCovariance(model, *image)) {
    Eigen::Matrix<double, 3, 6> jacobian;
    constexpr double kStep = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
      Eigen::Vector3d moved[2];
      for (int side = 0; side < 2; ++side) {
        delta(k) = side == 0 ? kStep : -kStep;
        Eigen::Vector3d eye, ray;
        WorldRay(camera, Perturbed(image->cam_from_world, delta), mark.pixel, &eye, &ray);
        moved[side] = intersect(eye, ray).value_or(located.point);
      }
      jacobian.col(k) = (moved[0] - moved[1]) / (2.0 * kStep);
    }
    located.pose_variance = (jacobian * *covariance * jacobian.transpose()).trace();
  }
  located.sigma = std::sqrt(std::pow(located.plane_sigma / cosine, 2) +
                            2.0 * std::pow(located.ray_sigma / cosine, 2) + located.pose_variance);
  located.located = true;
  return located;
}

std::vector<LocatedLabel> CombineLabels(const Reconstruction& model,
                                        const std::vector<LocatedMark>& marks,
                                        const std::unordered_set<image_t>& reference_images,
                                        const MarkLocationOptions& options) {
  ThrowIfInvalid(options, "MarkLocationOptions");
  std::map<std::string, std::vector<size_t>> by_label;
  for (size_t i = 0; i < marks.size(); ++i) {
    if (marks[i].has_ray) by_label[marks[i].mark.label].push_back(i);
  }
  std::vector<LocatedLabel> labels;
  for (const auto& [name, indices] : by_label) {
    LocatedLabel label;
    label.label = name;
    // The rays used: the largest set within consistency_sigmas (lateral,
    // over each ray's sigma) of the point two of them span (every pair
    // tried: a label has a handful of marks), then triangulated together.
    std::vector<size_t> rays;
    Eigen::Vector3d triangulated = Eigen::Vector3d::Zero();
    Eigen::Matrix3d triangulated_covariance = Eigen::Matrix3d::Zero();
    const auto triangulate = [&](const std::vector<size_t>& used, Eigen::Vector3d* point,
                                 Eigen::Matrix3d* covariance) {
      std::vector<double> distances(used.size(), 1.0);
      for (int iteration = 0; iteration < 3; ++iteration) {
        Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
        Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
        for (size_t k = 0; k < used.size(); ++k) {
          AddRay(marks[used[k]], distances[k], &information, &weighted);
        }
        *covariance = information.inverse();
        *point = *covariance * weighted;
        for (size_t k = 0; k < used.size(); ++k) {
          distances[k] = marks[used[k]].ray.dot(*point - marks[used[k]].eye);
          if (!(distances[k] > 0.0)) return false;  // behind a camera
        }
      }
      return true;
    };
    const auto within = [&](size_t i, const Eigen::Vector3d& point) {
      const LocatedMark& mark = marks[i];
      const Eigen::Vector3d offset = point - mark.eye;
      const double distance = mark.ray.dot(offset);
      return distance > 0.0 && (offset - distance * mark.ray).norm() <=
                                   options.consistency_sigmas * distance * mark.ray_angle_sigma;
    };
    for (size_t a = 0; a < indices.size(); ++a) {
      for (size_t b = a + 1; b < indices.size(); ++b) {
        Eigen::Vector3d point;
        Eigen::Matrix3d covariance;
        if (AngleDeg(marks[indices[a]].ray, marks[indices[b]].ray) <
                options.min_triangulation_angle_deg ||
            !triangulate({indices[a], indices[b]}, &point, &covariance)) {
          continue;
        }
        std::vector<size_t> consensus;
        for (const size_t i : indices) {
          if (within(i, point)) consensus.push_back(i);
        }
        if (consensus.size() > rays.size()) rays = consensus;
      }
    }
    label.triangulated =
        rays.size() >= 2 && triangulate(rays, &triangulated, &triangulated_covariance);
    for (const size_t i : indices) {
      if (!marks[i].located) continue;
      const double gate = options.consistency_sigmas * std::sqrt(marks[i].sigma * marks[i].sigma +
                                                                 triangulated_covariance.trace());
      const bool ray_dropped = std::find(rays.begin(), rays.end(), i) == rays.end();
      if (label.triangulated && (ray_dropped || (marks[i].point - triangulated).norm() > gate)) {
        label.inconsistent.push_back(i);
      } else {
        label.marks.push_back(i);
      }
    }
    // Marks whose surface points contradict one another (further apart than
    // consistency_sigmas of their sigmas): while a pair does, the mark in the
    // most such pairs is left out, of equals the less certain (two rays
    // spanning a few degrees do not decide between their surfaces).
    while (label.marks.size() >= 2) {
      std::vector<int> num_conflicts(label.marks.size(), 0);
      for (size_t a = 0; a < label.marks.size(); ++a) {
        for (size_t b = a + 1; b < label.marks.size(); ++b) {
          const LocatedMark& mark_a = marks[label.marks[a]];
          const LocatedMark& mark_b = marks[label.marks[b]];
          if ((mark_a.point - mark_b.point).norm() >
              options.consistency_sigmas * std::hypot(mark_a.sigma, mark_b.sigma)) {
            ++num_conflicts[a];
            ++num_conflicts[b];
          }
        }
      }
      size_t worst = 0;
      for (size_t k = 1; k < label.marks.size(); ++k) {
        if (std::make_pair(num_conflicts[k], marks[label.marks[k]].sigma) >
            std::make_pair(num_conflicts[worst], marks[label.marks[worst]].sigma)) {
          worst = k;
        }
      }
      if (num_conflicts[worst] == 0) break;
      label.inconsistent.push_back(label.marks[worst]);
      label.marks.erase(label.marks.begin() + static_cast<std::ptrdiff_t>(worst));
    }
    if (label.marks.empty() && !label.triangulated) continue;

    // Minimises sum |(I - r r^T)(X - c)|^2 / s_r^2 + (n . X - d)^2 / s_n^2
    // over the marks (the rays of all, triangulated; the tangent planes of
    // the consistent): normal equations H X = b.
    Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
    double pose_variance_sum = 0.0;
    std::unordered_set<point3D_t> surface;
    const Eigen::Vector3d anchor = label.triangulated ? triangulated : marks[label.marks[0]].point;
    for (const size_t i : label.triangulated ? rays : label.marks) {
      AddRay(marks[i], std::max(1e-9, marks[i].ray.dot(anchor - marks[i].eye)), &information,
             &weighted);
    }
    for (const size_t i : label.marks) {
      const LocatedMark& mark = marks[i];
      const Eigen::Matrix3d along =
          mark.normal * mark.normal.transpose() / (mark.plane_sigma * mark.plane_sigma);
      information += along;
      weighted += along * mark.point;
      normal_sum += mark.normal;
      pose_variance_sum += mark.pose_variance;
      surface.insert(mark.surface_points.begin(), mark.surface_points.end());
    }
    // Placed by its rays alone: the normal faces the cameras.
    if (label.marks.empty()) {
      for (const size_t i : rays) normal_sum -= marks[i].ray;
    }
    const Eigen::Matrix3d covariance = information.inverse();
    label.point = covariance * weighted;
    label.normal = normal_sum.normalized();
    const double num_used = static_cast<double>(std::max<size_t>(1, label.marks.size()));
    label.sigma = std::sqrt(covariance.trace() + pose_variance_sum / (num_used * num_used));

    for (const image_t image_id : reference_images) {
      if (!model.ExistsImage(image_id)) continue;
      const Image& image = model.GetImage(image_id);
      const Camera& camera = model.GetCamera(image.camera_id);
      const std::optional<Eigen::Vector2d> pixel =
          ProjectIntoImage(camera, image.cam_from_world, label.point);
      if (!pixel || !InImage(camera, *pixel, options.view_border_fraction)) continue;
      const Eigen::Vector3d to_eye = ProjectionCenter(image.cam_from_world) - label.point;
      const double angle_deg = AngleDeg(label.normal, to_eye.normalized());
      if (angle_deg > options.max_view_angle_deg) continue;
      // The share of the spot's surface points in this image that it observes.
      size_t num_seen = 0, num_in_image = 0;
      for (const point3D_t id : surface) {
        const Point3D& point = model.GetPoint3D(id);
        if (!ProjectIntoImage(camera, image.cam_from_world, point.xyz)) continue;
        ++num_in_image;
        num_seen += Observes(point, image_id);
      }
      const double visibility =
          num_in_image == 0 ? 0.0
                            : static_cast<double>(num_seen) / static_cast<double>(num_in_image);
      // A label placed by its rays alone has no surface points to check.
      if (!surface.empty() && (visibility < options.min_view_visibility || num_seen == 0)) continue;
      SpotView view;
      view.image_id = image_id;
      view.name = image.name;
      view.pixel = *pixel;
      view.angle_deg = angle_deg;
      view.distance = to_eye.norm();
      view.visibility = visibility;
      view.score = std::cos(angle_deg * M_PI / 180.0) / view.distance;
      label.views.push_back(view);
    }
    std::sort(label.views.begin(), label.views.end(), [](const SpotView& a, const SpotView& b) {
      return a.score != b.score ? a.score > b.score : a.image_id < b.image_id;
    });
    if (label.views.size() > static_cast<size_t>(options.num_views)) {
      label.views.resize(options.num_views);
    }
    labels.push_back(label);
  }
  return labels;
}

}  // namespace anchorloc
