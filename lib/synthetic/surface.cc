#include "synthetic/surface.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "util/error.h"

namespace anchorloc {
namespace {

// Coordinates of a world vector in a frame's (u, v, normal) basis.
Eigen::Vector3d ToLocal(const SurfaceFrame& frame, const Eigen::Vector3d& vector) {
  return Eigen::Vector3d(frame.u_axis.dot(vector), frame.v_axis.dot(vector),
                         frame.normal.dot(vector));
}

// The ray parameter where a ray meets a frame's plane, or nullopt if it is
// parallel or the hit lies outside (t_min, t_max).
std::optional<double> IntersectPlane(const SurfaceFrame& frame, const Ray& ray, double t_min,
                                     double t_max) {
  const double denominator = frame.normal.dot(ray.direction);
  if (std::abs(denominator) < 1e-15) return std::nullopt;
  const double t = frame.normal.dot(frame.origin - ray.origin) / denominator;
  if (!(t > t_min && t < t_max)) return std::nullopt;
  return t;
}

SurfaceHit PlanarHit(const SurfaceFrame& frame, const Ray& ray, double t,
                     const Eigen::Vector2d& uv) {
  SurfaceHit hit;
  hit.t = t;
  hit.point = ray.At(t);
  hit.uv = uv;
  hit.normal = frame.normal.dot(ray.direction) < 0.0 ? frame.normal : -frame.normal;
  return hit;
}

Eigen::Vector2d PlaneCoordinates(const SurfaceFrame& frame, const Eigen::Vector3d& point) {
  const Eigen::Vector3d offset = point - frame.origin;
  return Eigen::Vector2d(frame.u_axis.dot(offset), frame.v_axis.dot(offset));
}

Eigen::Vector3d PlanePoint(const SurfaceFrame& frame, const Eigen::Vector2d& uv) {
  return frame.origin + uv.x() * frame.u_axis + uv.y() * frame.v_axis;
}

}  // namespace

SurfaceFrame SurfaceFrame::FromNormal(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal,
                                      const Eigen::Vector3d& u_hint) {
  const double normal_norm = normal.norm();
  if (!(normal_norm > 0.0)) ThrowError("SurfaceFrame: zero normal");
  SurfaceFrame frame;
  frame.origin = origin;
  frame.normal = normal / normal_norm;
  const Eigen::Vector3d u = u_hint - u_hint.dot(frame.normal) * frame.normal;
  if (!(u.norm() > 1e-9 * std::max(1.0, u_hint.norm()))) {
    ThrowError("SurfaceFrame: u_hint is zero or parallel to the normal");
  }
  frame.u_axis = u.normalized();
  frame.v_axis = frame.normal.cross(frame.u_axis);
  return frame;
}

Surface::Surface(TexturePtr texture) : texture_(std::move(texture)) {
  if (!texture_) ThrowError("Surface: null texture");
}

RectangleSurface::RectangleSurface(const SurfaceFrame& frame, double half_size_u_mm,
                                   double half_size_v_mm, TexturePtr texture)
    : Surface(std::move(texture)),
      frame_(frame),
      half_size_u_mm_(half_size_u_mm),
      half_size_v_mm_(half_size_v_mm) {
  if (!(half_size_u_mm > 0.0 && half_size_v_mm > 0.0)) {
    ThrowError("RectangleSurface: half sizes must be > 0");
  }
}

std::optional<SurfaceHit> RectangleSurface::Intersect(const Ray& ray, double t_min,
                                                      double t_max) const {
  const std::optional<double> t = IntersectPlane(frame_, ray, t_min, t_max);
  if (!t) return std::nullopt;
  const Eigen::Vector2d uv = PlaneCoordinates(frame_, ray.At(*t));
  if (std::abs(uv.x()) > half_size_u_mm_ || std::abs(uv.y()) > half_size_v_mm_) {
    return std::nullopt;
  }
  return PlanarHit(frame_, ray, *t, uv);
}

Eigen::Vector3d RectangleSurface::PointAt(const Eigen::Vector2d& uv_mm) const {
  return PlanePoint(frame_, uv_mm);
}

Eigen::Vector2d RectangleSurface::SurfaceCoordinates(const Eigen::Vector3d& point) const {
  return PlaneCoordinates(frame_, point);
}

AnnulusSurface::AnnulusSurface(const SurfaceFrame& frame, double inner_radius_mm,
                               double outer_radius_mm, TexturePtr texture)
    : Surface(std::move(texture)),
      frame_(frame),
      inner_radius_mm_(inner_radius_mm),
      outer_radius_mm_(outer_radius_mm) {
  if (!(inner_radius_mm >= 0.0 && outer_radius_mm > inner_radius_mm)) {
    ThrowError("AnnulusSurface: need 0 <= inner_radius < outer_radius");
  }
}

std::optional<SurfaceHit> AnnulusSurface::Intersect(const Ray& ray, double t_min,
                                                    double t_max) const {
  const std::optional<double> t = IntersectPlane(frame_, ray, t_min, t_max);
  if (!t) return std::nullopt;
  const Eigen::Vector2d uv = PlaneCoordinates(frame_, ray.At(*t));
  const double radius_squared = uv.squaredNorm();
  if (radius_squared > outer_radius_mm_ * outer_radius_mm_ ||
      radius_squared < inner_radius_mm_ * inner_radius_mm_) {
    return std::nullopt;
  }
  return PlanarHit(frame_, ray, *t, uv);
}

Eigen::Vector3d AnnulusSurface::PointAt(const Eigen::Vector2d& uv_mm) const {
  return PlanePoint(frame_, uv_mm);
}

Eigen::Vector2d AnnulusSurface::SurfaceCoordinates(const Eigen::Vector3d& point) const {
  return PlaneCoordinates(frame_, point);
}

CylinderSurface::CylinderSurface(const SurfaceFrame& frame, double radius_mm, double z_min_mm,
                                 double z_max_mm, CylinderSide side, TexturePtr texture)
    : Surface(std::move(texture)),
      frame_(frame),
      radius_mm_(radius_mm),
      z_min_mm_(z_min_mm),
      z_max_mm_(z_max_mm),
      side_(side) {
  if (!(radius_mm > 0.0 && z_max_mm > z_min_mm)) {
    ThrowError("CylinderSurface: need radius > 0 and z_min < z_max");
  }
}

double CylinderSurface::Circumference() const { return 2.0 * M_PI * radius_mm_; }

std::optional<SurfaceHit> CylinderSurface::Intersect(const Ray& ray, double t_min,
                                                     double t_max) const {
  const Eigen::Vector3d origin = ToLocal(frame_, ray.origin - frame_.origin);
  const Eigen::Vector3d direction = ToLocal(frame_, ray.direction);
  // |origin_xy + t direction_xy|^2 = r^2, written as a t^2 + 2 b t + c = 0.
  const double a = direction.x() * direction.x() + direction.y() * direction.y();
  if (a < 1e-15) return std::nullopt;  // parallel to the axis
  const double b = origin.x() * direction.x() + origin.y() * direction.y();
  const double c = origin.x() * origin.x() + origin.y() * origin.y() - radius_mm_ * radius_mm_;
  const double discriminant = b * b - a * c;
  if (discriminant < 0.0) return std::nullopt;
  // The cancellation-free pair of roots (Press et al., Numerical Recipes 5.6).
  const double q = -(b + std::copysign(std::sqrt(discriminant), b));
  double roots[2] = {q / a, q != 0.0 ? c / q : q / a};
  if (roots[0] > roots[1]) std::swap(roots[0], roots[1]);
  for (const double t : roots) {
    if (!(t > t_min && t < t_max)) continue;
    const Eigen::Vector3d local = origin + t * direction;
    if (local.z() < z_min_mm_ || local.z() > z_max_mm_) continue;
    const Eigen::Vector2d radial = Eigen::Vector2d(local.x(), local.y()) / radius_mm_;
    // > 0: the ray leaves the cylinder here, so it sees the inner wall.
    const double outward = radial.x() * direction.x() + radial.y() * direction.y();
    if (side_ == CylinderSide::kInside && !(outward > 0.0)) continue;
    if (side_ == CylinderSide::kOutside && !(outward < 0.0)) continue;
    const Eigen::Vector3d outward_normal = radial.x() * frame_.u_axis + radial.y() * frame_.v_axis;
    SurfaceHit hit;
    hit.t = t;
    hit.point = ray.At(t);
    hit.normal = outward > 0.0 ? -outward_normal : outward_normal;
    hit.uv = Eigen::Vector2d(radius_mm_ * std::atan2(local.y(), local.x()), local.z());
    return hit;
  }
  return std::nullopt;
}

Eigen::Vector3d CylinderSurface::PointAt(const Eigen::Vector2d& uv_mm) const {
  const double phi = uv_mm.x() / radius_mm_;
  return frame_.origin +
         radius_mm_ * (std::cos(phi) * frame_.u_axis + std::sin(phi) * frame_.v_axis) +
         uv_mm.y() * frame_.normal;
}

Eigen::Vector2d CylinderSurface::SurfaceCoordinates(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d local = ToLocal(frame_, point - frame_.origin);
  return Eigen::Vector2d(radius_mm_ * std::atan2(local.y(), local.x()), local.z());
}

}  // namespace anchorloc
