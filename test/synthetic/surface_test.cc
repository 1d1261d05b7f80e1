#include "synthetic/surface.h"

#include <cmath>
#include <memory>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "synthetic/synthetic_scene.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Positions (mm) from closed-form intersections agree to rounding error.
constexpr double kPositionTolerance = 1e-9;

TexturePtr Grey() { return std::make_shared<ConstantTexture>(0.5); }

Ray MakeRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& toward) {
  Ray ray;
  ray.origin = origin;
  ray.direction = (toward - origin).normalized();
  return ray;
}

TEST(SurfaceFrame, OrthonormalRightHanded) {
  const SurfaceFrame frame =
      SurfaceFrame::FromNormal({1, 2, 3}, {0, 0, 2}, {1, 0, 1});  // hint not in plane
  EXPECT_NEAR((frame.u_axis - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((frame.v_axis - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((frame.normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_THROW(SurfaceFrame::FromNormal({0, 0, 0}, {0, 0, 1}, {0, 0, 5}), Error);
  EXPECT_THROW(SurfaceFrame::FromNormal({0, 0, 0}, {0, 0, 0}, {1, 0, 0}), Error);
}

TEST(RectangleSurface, HitInsideMissOutside) {
  const RectangleSurface rectangle(SurfaceFrame::FromNormal({0, 0, 100}, {0, 0, -1}, {1, 0, 0}),
                                   50.0, 20.0, Grey());
  const auto hit = rectangle.Intersect(MakeRay({0, 0, 0}, {10, -5, 100}), 0.0, 1e9);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR((hit->point - Eigen::Vector3d(10, -5, 100)).norm(), 0.0, kPositionTolerance);
  EXPECT_NEAR(hit->t, Eigen::Vector3d(10, -5, 100).norm(), kPositionTolerance);
  // Frame: u = x, normal = -z, so v = normal x u = -y.
  EXPECT_NEAR((hit->uv - Eigen::Vector2d(10, 5)).norm(), 0.0, kPositionTolerance);
  EXPECT_NEAR((hit->normal - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-15);  // faces the ray
  EXPECT_FALSE(rectangle.Intersect(MakeRay({0, 0, 0}, {10, 25, 100}), 0.0, 1e9));
  EXPECT_FALSE(rectangle.Intersect(MakeRay({0, 0, 0}, {60, 0, 100}), 0.0, 1e9));
  EXPECT_FALSE(rectangle.Intersect(MakeRay({0, 0, 0}, {0, 0, -100}), 0.0, 1e9));  // behind
  EXPECT_FALSE(rectangle.Intersect(MakeRay({0, 0, 0}, {0, 0, 100}), 0.0, 99.0));  // t_max
  // Seen from behind, the normal flips to face that ray.
  const auto back = rectangle.Intersect(MakeRay({0, 0, 200}, {0, 0, 100}), 0.0, 1e9);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR((back->normal - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-15);
}

TEST(AnnulusSurface, RingOnly) {
  const AnnulusSurface annulus(SurfaceFrame::FromNormal({0, 0, 50}, {0, 0, 1}, {1, 0, 0}), 10.0,
                               30.0, Grey());
  EXPECT_FALSE(annulus.Intersect(MakeRay({0, 0, 0}, {5, 0, 50}), 0.0, 1e9));   // hole
  EXPECT_FALSE(annulus.Intersect(MakeRay({0, 0, 0}, {0, 31, 50}), 0.0, 1e9));  // outside
  const auto hit = annulus.Intersect(MakeRay({0, 0, 0}, {0, 20, 50}), 0.0, 1e9);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR((hit->uv - Eigen::Vector2d(0, 20)).norm(), 0.0, kPositionTolerance);
}

TEST(CylinderSurface, InsideWallSeenFromTheAxis) {
  const CylinderSurface cylinder(SurfaceFrame::FromNormal({0, 0, 0}, {0, 0, 1}, {1, 0, 0}), 160.0,
                                 0.0, 80.0, CylinderSide::kInside, Grey());
  const double phi = 0.7;
  const Eigen::Vector3d target(160.0 * std::cos(phi), 160.0 * std::sin(phi), 60.0);
  const auto hit = cylinder.Intersect(MakeRay({0, 0, 40}, target), 0.0, 1e9);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR((hit->point - target).norm(), 0.0, kPositionTolerance);
  EXPECT_NEAR((hit->uv - Eigen::Vector2d(160.0 * phi, 60.0)).norm(), 0.0, kPositionTolerance);
  // The normal points back inwards, towards the viewer.
  EXPECT_LT(hit->normal.dot(Eigen::Vector3d(target.x(), target.y(), 0)), 0.0);
  // Above the height limit: no hit.
  EXPECT_FALSE(cylinder.Intersect(MakeRay({0, 0, 40}, {160, 0, 90}), 0.0, 1e9));
  // The outer face of the same cylinder cannot be seen from inside.
  const CylinderSurface outer(SurfaceFrame::FromNormal({0, 0, 0}, {0, 0, 1}, {1, 0, 0}), 160.0, 0.0,
                              80.0, CylinderSide::kOutside, Grey());
  EXPECT_FALSE(outer.Intersect(MakeRay({0, 0, 40}, target), 0.0, 1e9));
}

TEST(CylinderSurface, OutsideAndInsideFromOutside) {
  const SurfaceFrame frame = SurfaceFrame::FromNormal({0, 0, 0}, {0, 0, 1}, {1, 0, 0});
  const Ray ray = MakeRay({-500, 0, 10}, {0, 0, 10});
  const CylinderSurface outside(frame, 100.0, 0.0, 80.0, CylinderSide::kOutside, Grey());
  const auto near = outside.Intersect(ray, 0.0, 1e9);
  ASSERT_TRUE(near.has_value());
  EXPECT_NEAR((near->point - Eigen::Vector3d(-100, 0, 10)).norm(), 0.0, kPositionTolerance);
  EXPECT_NEAR(std::abs(near->uv.x()), 100.0 * M_PI, kPositionTolerance);  // on the seam
  const CylinderSurface inside(frame, 100.0, 0.0, 80.0, CylinderSide::kInside, Grey());
  const auto far = inside.Intersect(ray, 0.0, 1e9);
  ASSERT_TRUE(far.has_value());
  EXPECT_NEAR((far->point - Eigen::Vector3d(100, 0, 10)).norm(), 0.0, kPositionTolerance);
  const CylinderSurface both(frame, 100.0, 0.0, 80.0, CylinderSide::kBoth, Grey());
  EXPECT_NEAR(both.Intersect(ray, 0.0, 1e9)->t, 400.0, kPositionTolerance);
  EXPECT_NEAR(both.Intersect(ray, 401.0, 1e9)->t, 600.0, kPositionTolerance);
  // Parallel to the axis: never hits.
  EXPECT_FALSE(both.Intersect(MakeRay({50, 0, -10}, {50, 0, 10}), 0.0, 1e9));
}

// For random surface points: a ray aimed at PointAt(uv) hits it and gives uv back.
TEST(Surface, PointAtAndIntersectionAgree) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const SurfaceFrame tilted =
      SurfaceFrame::FromNormal({10, -20, 30}, {0.3, -0.2, 1.0}, {1.0, 0.5, 0.0});
  const RectangleSurface rectangle(tilted, 80.0, 60.0, Grey());
  const AnnulusSurface annulus(tilted, 20.0, 70.0, Grey());
  const CylinderSurface cylinder(tilted, 100.0, -40.0, 40.0, CylinderSide::kInside, Grey());
  int num_checked = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d origin =
        tilted.origin + 20.0 * Eigen::Vector3d(unit(random), unit(random), unit(random)) +
        50.0 * tilted.normal;
    std::vector<std::pair<const Surface*, Eigen::Vector2d>> cases = {
        {&rectangle, Eigen::Vector2d(79.0 * unit(random), 59.0 * unit(random))},
        {&cylinder, Eigen::Vector2d(310.0 * unit(random), 39.0 * unit(random))}};
    const double radius = 45.0 + 24.0 * unit(random);
    const double angle = M_PI * unit(random);
    cases.push_back(
        {&annulus, Eigen::Vector2d(radius * std::cos(angle), radius * std::sin(angle))});
    for (const auto& [surface, uv] : cases) {
      const Eigen::Vector3d point = surface->PointAt(uv);
      EXPECT_NEAR((surface->SurfaceCoordinates(point) - uv).norm(), 0.0, kPositionTolerance);
      const Ray ray = MakeRay(
          surface == &cylinder
              ? tilted.origin + Eigen::Vector3d(unit(random), unit(random), unit(random)) * 10.0
              : origin,
          point);
      const auto hit = surface->Intersect(ray, 0.0, 1e9);
      ASSERT_TRUE(hit.has_value());
      EXPECT_NEAR((hit->point - point).norm(), 0.0, kPositionTolerance);
      EXPECT_NEAR((hit->uv - uv).norm(), 0.0, kPositionTolerance);
      ++num_checked;
    }
  }
  EXPECT_EQ(num_checked, 900);
}

TEST(SyntheticScene, NearestHitWins) {
  SyntheticScene scene;
  const auto plane_at = [](double z) {
    return std::make_shared<RectangleSurface>(
        SurfaceFrame::FromNormal({0, 0, z}, {0, 0, 1}, {1, 0, 0}), 100.0, 100.0, Grey());
  };
  EXPECT_EQ(scene.AddSurface(plane_at(200.0)), 0);
  EXPECT_EQ(scene.AddSurface(plane_at(100.0)), 1);
  EXPECT_EQ(scene.AddSurface(plane_at(300.0)), 2);
  const auto hit = scene.Intersect(MakeRay({0, 0, 0}, {0, 0, 1}));
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->surface_index, 1);
  EXPECT_NEAR(hit->t, 100.0, kPositionTolerance);
  EXPECT_FALSE(scene.Intersect(MakeRay({0, 0, 0}, {0, 0, -1})));
  EXPECT_THROW(scene.GetSurface(3), Error);
}

}  // namespace
}  // namespace anchorloc
