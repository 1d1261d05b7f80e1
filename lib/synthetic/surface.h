// Textured ray-cast primitives: finite rectangles, discs/annuli and cylinder
// patches. Each carries 2D surface coordinates in mm (the texture's domain)
// and maps them both ways to 3D, so ground truth is exact.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "synthetic/texture.h"

namespace anchorloc {

// A ray origin + t * direction, t >= 0; direction is unit length.
struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d At(double t) const { return origin + t * direction; }
};

// The nearest intersection of a ray with a surface.
struct SurfaceHit {
  double t = 0.0;                                     // distance along the ray (mm)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // world (mm)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, facing the ray origin
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();       // surface coordinates (mm)
  int surface_index = -1;                             // set by SyntheticScene
};

// A sphere that contains a surface: rays that miss it cannot hit the surface.
struct BoundingSphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius_mm = 0.0;
  // False only if no point of the sphere lies on the ray within (t_min, t_max).
  bool MayHit(const Ray& ray, double t_min, double t_max) const;
};

// An orthonormal right-handed frame (u, v, normal) at a point; built from a
// normal and a hint for u (projected onto the plane).
struct SurfaceFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v_axis = Eigen::Vector3d::UnitY();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();

  // Throws anchorloc::Error if the normal is zero or parallel to u_hint.
  static SurfaceFrame FromNormal(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal,
                                 const Eigen::Vector3d& u_hint);
};

// A textured surface that rays can hit.
class Surface {
 public:
  explicit Surface(TexturePtr texture);
  virtual ~Surface() = default;

  // Nearest hit with t in (t_min, t_max), or nullopt: IntersectDistance, then HitAt.
  std::optional<SurfaceHit> Intersect(const Ray& ray, double t_min, double t_max) const;
  // Distance *t in (t_min, t_max) of the nearest hit; false if none. The
  // cheap part of Intersect, which a scene runs on every surface.
  virtual bool IntersectDistance(const Ray& ray, double t_min, double t_max, double* t) const = 0;
  // The hit record (point, normal facing the ray, uv) at a distance t that
  // IntersectDistance returned for this ray; surface_index is left at -1.
  virtual SurfaceHit HitAt(const Ray& ray, double t) const = 0;
  // A sphere containing the surface.
  virtual BoundingSphere Bounds() const = 0;
  // World point at surface coordinates uv (mm); ignores the surface's limits.
  virtual Eigen::Vector3d PointAt(const Eigen::Vector2d& uv_mm) const = 0;
  // Surface coordinates (mm) of a world point on the surface (the inverse of
  // PointAt; off-surface points are projected onto it first).
  virtual Eigen::Vector2d SurfaceCoordinates(const Eigen::Vector3d& point) const = 0;

  const Texture& texture() const { return *texture_; }

 private:
  TexturePtr texture_;
};

// A rectangle |u| <= half_size_u, |v| <= half_size_v about frame.origin; uv
// are plane coordinates along the frame axes. Visible from both sides.
class RectangleSurface : public Surface {
 public:
  RectangleSurface(const SurfaceFrame& frame, double half_size_u_mm, double half_size_v_mm,
                   TexturePtr texture);
  bool IntersectDistance(const Ray& ray, double t_min, double t_max, double* t) const override;
  SurfaceHit HitAt(const Ray& ray, double t) const override;
  BoundingSphere Bounds() const override;
  Eigen::Vector3d PointAt(const Eigen::Vector2d& uv_mm) const override;
  Eigen::Vector2d SurfaceCoordinates(const Eigen::Vector3d& point) const override;

 private:
  SurfaceFrame frame_;
  double half_size_u_mm_;
  double half_size_v_mm_;
};

// An annulus inner_radius <= |uv| <= outer_radius about frame.origin (a disc
// when inner_radius = 0); uv are plane coordinates. Visible from both sides.
class AnnulusSurface : public Surface {
 public:
  AnnulusSurface(const SurfaceFrame& frame, double inner_radius_mm, double outer_radius_mm,
                 TexturePtr texture);
  bool IntersectDistance(const Ray& ray, double t_min, double t_max, double* t) const override;
  SurfaceHit HitAt(const Ray& ray, double t) const override;
  BoundingSphere Bounds() const override;
  Eigen::Vector3d PointAt(const Eigen::Vector2d& uv_mm) const override;
  Eigen::Vector2d SurfaceCoordinates(const Eigen::Vector3d& point) const override;

 private:
  SurfaceFrame frame_;
  double inner_radius_mm_;
  double outer_radius_mm_;
};

// Which side of a cylinder reflects: the inner wall (seen from inside, e.g.
// an outer liner), the outer wall (e.g. an inner liner or a pillar), or both.
enum class CylinderSide { kInside, kOutside, kBoth };

// A cylinder of a radius about the axis through frame.origin along
// frame.normal, for heights z_min <= z <= z_max along the axis. Surface
// coordinates: u = radius * phi (arc length, phi in (-pi, pi] from
// frame.u_axis towards frame.v_axis), v = z.
class CylinderSurface : public Surface {
 public:
  CylinderSurface(const SurfaceFrame& frame, double radius_mm, double z_min_mm, double z_max_mm,
                  CylinderSide side, TexturePtr texture);
  bool IntersectDistance(const Ray& ray, double t_min, double t_max, double* t) const override;
  SurfaceHit HitAt(const Ray& ray, double t) const override;
  BoundingSphere Bounds() const override;
  Eigen::Vector3d PointAt(const Eigen::Vector2d& uv_mm) const override;
  Eigen::Vector2d SurfaceCoordinates(const Eigen::Vector3d& point) const override;

  double radius_mm() const { return radius_mm_; }
  // Circumference (mm): the u period to give periodic textures.
  double Circumference() const;

 private:
  // Coordinates in the frame; a shortcut when the frame is the world's axes
  // (the combustor liners), the common case on every ray.
  Eigen::Vector3d ToLocal(const Eigen::Vector3d& vector) const;

  SurfaceFrame frame_;
  bool world_axes_ = false;
  double radius_mm_;
  double z_min_mm_;
  double z_max_mm_;
  CylinderSide side_;
};

}  // namespace anchorloc
