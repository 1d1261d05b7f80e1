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

// The ray parameter where a ray meets a frame's plane; false if it is
// parallel or the hit lies outside (t_min, t_max).
bool IntersectPlane(const SurfaceFrame& frame, const Ray& ray, double t_min, double t_max,
                    double* t) {
  const double denominator = frame.normal.dot(ray.direction);
  if (std::abs(denominator) < 1e-15) return false;
  *t = frame.normal.dot(frame.origin - ray.origin) / denominator;
  return *t > t_min && *t < t_max;
}

Eigen::Vector2d PlaneCoordinates(const SurfaceFrame& frame, const Eigen::Vector3d& point) {
  const Eigen::Vector3d offset = point - frame.origin;
  return Eigen::Vector2d(frame.u_axis.dot(offset), frame.v_axis.dot(offset));
}

Eigen::Vector3d PlanePoint(const SurfaceFrame& frame, const Eigen::Vector2d& uv) {
  return frame.origin + uv.x() * frame.u_axis + uv.y() * frame.v_axis;
}

SurfaceHit PlanarHit(const SurfaceFrame& frame, const Ray& ray, double t) {
  SurfaceHit hit;
  hit.t = t;
  hit.point = ray.At(t);
  hit.uv = PlaneCoordinates(frame, hit.point);
  hit.normal = frame.normal.dot(ray.direction) < 0.0 ? frame.normal : -frame.normal;
  return hit;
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

bool BoundingSphere::MayHit(const Ray& ray, double t_min, double t_max) const {
  // Squared distances only: this runs for every surface on every ray.
  const Eigen::Vector3d to_center = center - ray.origin;
  const double t_closest = to_center.dot(ray.direction);
  const double center_squared = to_center.squaredNorm();
  const double radius_squared = radius_mm * radius_mm;
  const double half_chord_squared = radius_squared - (center_squared - t_closest * t_closest);
  if (half_chord_squared < 0.0) return false;  // the line misses the sphere
  // The chord is [t_closest - h, t_closest + h]; it must overlap (t_min, t_max).
  const bool ends_after_t_min =
      t_closest > t_min || (t_min - t_closest) * (t_min - t_closest) < half_chord_squared;
  const bool starts_before_t_max =
      t_closest < t_max || (t_closest - t_max) * (t_closest - t_max) < half_chord_squared;
  return ends_after_t_min && starts_before_t_max;
}

Surface::Surface(TexturePtr texture) : texture_(std::move(texture)) {
  if (!texture_) ThrowError("Surface: null texture");
}

std::optional<SurfaceHit> Surface::Intersect(const Ray& ray, double t_min, double t_max) const {
  double t = 0.0;
  if (!IntersectDistance(ray, t_min, t_max, &t)) return std::nullopt;
  return HitAt(ray, t);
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

bool RectangleSurface::IntersectDistance(const Ray& ray, double t_min, double t_max,
                                         double* t) const {
  if (!IntersectPlane(frame_, ray, t_min, t_max, t)) return false;
  const Eigen::Vector2d uv = PlaneCoordinates(frame_, ray.At(*t));
  return std::abs(uv.x()) <= half_size_u_mm_ && std::abs(uv.y()) <= half_size_v_mm_;
}

SurfaceHit RectangleSurface::HitAt(const Ray& ray, double t) const {
  return PlanarHit(frame_, ray, t);
}

BoundingSphere RectangleSurface::Bounds() const {
  return {frame_.origin, std::hypot(half_size_u_mm_, half_size_v_mm_)};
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

bool AnnulusSurface::IntersectDistance(const Ray& ray, double t_min, double t_max,
                                       double* t) const {
  if (!IntersectPlane(frame_, ray, t_min, t_max, t)) return false;
  const double radius_squared = PlaneCoordinates(frame_, ray.At(*t)).squaredNorm();
  return radius_squared <= outer_radius_mm_ * outer_radius_mm_ &&
         radius_squared >= inner_radius_mm_ * inner_radius_mm_;
}

SurfaceHit AnnulusSurface::HitAt(const Ray& ray, double t) const {
  return PlanarHit(frame_, ray, t);
}

BoundingSphere AnnulusSurface::Bounds() const { return {frame_.origin, outer_radius_mm_}; }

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
  world_axes_ = frame_.u_axis == Eigen::Vector3d::UnitX() &&
                frame_.v_axis == Eigen::Vector3d::UnitY() &&
                frame_.normal == Eigen::Vector3d::UnitZ();
}

Eigen::Vector3d CylinderSurface::ToLocal(const Eigen::Vector3d& vector) const {
  return world_axes_ ? vector : anchorloc::ToLocal(frame_, vector);
}

double CylinderSurface::Circumference() const { return 2.0 * M_PI * radius_mm_; }

bool CylinderSurface::IntersectDistance(const Ray& ray, double t_min, double t_max,
                                        double* t) const {
  const Eigen::Vector3d origin = ToLocal(ray.origin - frame_.origin);
  const Eigen::Vector3d direction = ToLocal(ray.direction);
  // |origin_xy + t direction_xy|^2 = r^2, written as a t^2 + 2 b t + c = 0.
  const double a = direction.x() * direction.x() + direction.y() * direction.y();
  if (a < 1e-15) return false;  // parallel to the axis
  const double b = origin.x() * direction.x() + origin.y() * direction.y();
  const double c = origin.x() * origin.x() + origin.y() * origin.y() - radius_mm_ * radius_mm_;
  const double discriminant = b * b - a * c;
  if (discriminant < 0.0) return false;
  // The cancellation-free pair of roots (Press et al., Numerical Recipes
  // 5.6): q / a and c / q with q = -(b + sign(b) sqrt(D)). The smaller root
  // enters the cylinder (the outer wall), the larger leaves it (the inner
  // wall); one side needs only its own root, and one division.
  const double q = -(b + std::copysign(std::sqrt(discriminant), b));
  auto accept = [&](double root) {
    if (!(root > t_min && root < t_max)) return false;
    const double z = origin.z() + root * direction.z();
    if (z < z_min_mm_ || z > z_max_mm_) return false;
    *t = root;
    return true;
  };
  // b >= 0: q <= 0, so q / a is the smaller root; b < 0: c / q is.
  auto smaller = [&]() { return b >= 0.0 ? q / a : (q != 0.0 ? c / q : 0.0); };
  auto larger = [&]() { return b >= 0.0 ? (q != 0.0 ? c / q : 0.0) : q / a; };
  switch (side_) {
    case CylinderSide::kInside: return accept(larger());
    case CylinderSide::kOutside: return accept(smaller());
    case CylinderSide::kBoth: return accept(smaller()) || accept(larger());
  }
  return false;
}

SurfaceHit CylinderSurface::HitAt(const Ray& ray, double t) const {
  const Eigen::Vector3d local = ToLocal(ray.At(t) - frame_.origin);
  const Eigen::Vector3d direction = ToLocal(ray.direction);
  const Eigen::Vector2d radial = Eigen::Vector2d(local.x(), local.y()) / radius_mm_;
  // > 0: the ray leaves the cylinder here, so it sees the inner wall.
  const double outward = radial.x() * direction.x() + radial.y() * direction.y();
  const Eigen::Vector3d outward_normal = radial.x() * frame_.u_axis + radial.y() * frame_.v_axis;
  SurfaceHit hit;
  hit.t = t;
  hit.point = ray.At(t);
  hit.normal = outward > 0.0 ? -outward_normal : outward_normal;
  hit.uv = Eigen::Vector2d(radius_mm_ * std::atan2(local.y(), local.x()), local.z());
  return hit;
}

BoundingSphere CylinderSurface::Bounds() const {
  const double half_height = 0.5 * (z_max_mm_ - z_min_mm_);
  return {frame_.origin + (z_min_mm_ + half_height) * frame_.normal,
          std::hypot(radius_mm_, half_height)};
}

Eigen::Vector3d CylinderSurface::PointAt(const Eigen::Vector2d& uv_mm) const {
  const double phi = uv_mm.x() / radius_mm_;
  return frame_.origin +
         radius_mm_ * (std::cos(phi) * frame_.u_axis + std::sin(phi) * frame_.v_axis) +
         uv_mm.y() * frame_.normal;
}

Eigen::Vector2d CylinderSurface::SurfaceCoordinates(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d local = ToLocal(point - frame_.origin);
  return Eigen::Vector2d(radius_mm_ * std::atan2(local.y(), local.x()), local.z());
}

}  // namespace anchorloc
