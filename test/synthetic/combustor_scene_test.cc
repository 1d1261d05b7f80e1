#include "synthetic/combustor_scene.h"

#include <cmath>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "synthetic/combustor_textures.h"
#include "util/error.h"

namespace anchorloc {
namespace {

constexpr double kDegree = M_PI / 180.0;

// Coarse textures: these tests look at geometry and repetition, not detail.
CombustorOptions FastOptions() {
  CombustorOptions options;
  options.texel_mm = 0.5;
  return options;
}

Ray RayFrom(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  Ray ray;
  ray.origin = origin;
  ray.direction = direction.normalized();
  return ray;
}

// The chamber is closed: from any point inside the annulus every direction
// hits a wall, and the hit lies on the wall the geometry says.
TEST(CombustorScene, ClosedAnnulusAndWallsWhereExpected) {
  const CombustorScene combustor = MakeCombustorScene(FastOptions());
  std::mt19937 random(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const double angle = M_PI * unit(random);
    const double radius = 130.0 + 20.0 * unit(random);
    const Eigen::Vector3d eye(radius * std::cos(angle), radius * std::sin(angle),
                              40.0 + 30.0 * unit(random));
    const Ray ray = RayFrom(eye, {unit(random), unit(random), unit(random)});
    const std::optional<SurfaceHit> hit = combustor.scene.Intersect(ray);
    ASSERT_TRUE(hit.has_value()) << k;
    const Eigen::Vector3d& p = hit->point;
    const double r = std::hypot(p.x(), p.y());
    if (hit->surface_index == combustor.outer_liner) {
      EXPECT_NEAR(r, 160.0, 1e-9);
    } else if (hit->surface_index == combustor.inner_liner) {
      EXPECT_NEAR(r, 100.0, 1e-9);
    } else if (hit->surface_index == combustor.dome) {
      EXPECT_NEAR(p.z(), 80.0, 1e-9);
    } else if (hit->surface_index == combustor.exit) {
      EXPECT_NEAR(p.z(), 0.0, 1e-9);
    } else {
      // The guide tube, near the port.
      EXPECT_LT((p - combustor.insert_point).norm(), 30.0);
    }
    EXPECT_LT(hit->normal.dot(ray.direction), 0.0);  // faces the viewer
  }
  EXPECT_NEAR((combustor.insert_point - Eigen::Vector3d(160.0, 0.0, 55.0)).norm(), 0.0, 1e-12);
  ASSERT_EQ(combustor.landmarks.size(), 20u);
  for (const SceneLandmark& landmark : combustor.landmarks) {
    EXPECT_NEAR(landmark.center.z(), 80.0, 1e-12);
    EXPECT_NEAR(std::hypot(landmark.center.x(), landmark.center.y()), 130.0, 1e-9);
  }
}

// Repetition: the dome pattern (before soot) is identical under a rotation
// by whole swirler sectors, and differs half a sector away.
TEST(CombustorScene, SwirlerSectorsAreIdentical) {
  SwirlerDomeOptions options;
  const SwirlerDomeTexture dome(std::make_shared<ConstantTexture>(0.5), options);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> radius(100.0, 160.0), angle(-M_PI, M_PI);
  const double sector = 2.0 * M_PI / options.num_swirlers;
  int num_differing_neighbours = 0;
  for (int k = 0; k < 3000; ++k) {
    const double r = radius(random), a = angle(random);
    const Eigen::Vector2d uv = r * Eigen::Vector2d(std::cos(a), std::sin(a));
    const Eigen::Vector2d rotated =
        r * Eigen::Vector2d(std::cos(a + 7 * sector), std::sin(a + 7 * sector));
    EXPECT_NEAR(dome.Albedo(uv), dome.Albedo(rotated), 1e-9) << r << " " << a;
    const Eigen::Vector2d half =
        r * Eigen::Vector2d(std::cos(a + 0.5 * sector), std::sin(a + 0.5 * sector));
    if (std::abs(dome.Albedo(uv) - dome.Albedo(half)) > 0.05) ++num_differing_neighbours;
  }
  EXPECT_GT(num_differing_neighbours, 100);  // a half sector away it does differ
  // The swirler nozzle: a dark orifice inside a bright tip at each centre.
  for (int k = 0; k < options.num_swirlers; ++k) {
    const Eigen::Vector2d center = dome.SwirlerCenter(k);
    EXPECT_LT(dome.Albedo(center), 0.1);
    EXPECT_GT(
        dome.Albedo(center + Eigen::Vector2d(
                                 0.5 * (options.orifice_radius_mm + options.tip_radius_mm), 0.0)),
        0.8);
  }
}

TEST(CombustorScene, SootVariesSlowlyAndStreaksRepeat) {
  SootOptions options;
  const SootTexture soot(options, RingCoordinates::kCylinder, 160.0, 80.0);
  double lowest = 1.0, highest = 0.0;
  for (double a = -M_PI; a < M_PI; a += 0.01) {
    const double f = soot.Factor(a, 30.0);
    lowest = std::min(lowest, f);
    highest = std::max(highest, f);
    EXPECT_GE(f, (1.0 - options.strength) * (1.0 - options.streak_strength) - 1e-12);
    EXPECT_LE(f, 1.0);
    // Slow: over 1 degree of ring angle the factor changes little.
    EXPECT_LT(std::abs(soot.Factor(a + kDegree, 30.0) - f), 0.05) << a;
  }
  EXPECT_GT(highest - lowest, 0.1);  // but it does vary around the ring
  // Periodic: the same at a and a + 2 pi.
  EXPECT_NEAR(soot.Factor(0.3, 20.0), soot.Factor(0.3 + 2.0 * M_PI, 20.0), 1e-12);
}

TEST(CombustorScene, InsertPointSeenFromNearbyNotThroughWalls) {
  const CombustorScene combustor = MakeCombustorScene(FastOptions());
  const Eigen::Vector3d near_port(130.0 * std::cos(-20 * kDegree), 130.0 * std::sin(-20 * kDegree),
                                  40.0);
  int num_visible = 0;
  for (const Eigen::Vector3d& point : combustor.insert_point_ring) {
    if (PointVisibleFrom(combustor.scene, near_port, point, combustor.outer_liner)) ++num_visible;
  }
  EXPECT_GE(num_visible, 4);
  // From the far side of the ring the inner liner hides it.
  const Eigen::Vector3d far_side(-130.0, 0.0, 40.0);
  for (const Eigen::Vector3d& point : combustor.insert_point_ring) {
    EXPECT_FALSE(PointVisibleFrom(combustor.scene, far_side, point, combustor.outer_liner));
  }
}

TEST(CombustorScene, RejectsInvalidOptions) {
  CombustorOptions options = FastOptions();
  options.outer_radius_mm = 110.0;  // annulus too narrow
  EXPECT_THROW(MakeCombustorScene(options), Error);
  options = FastOptions();
  options.port_height_mm = 75.0;  // port plate beyond the dome
  EXPECT_THROW(MakeCombustorScene(options), Error);
  options = FastOptions();
  options.cooling_hole_radius_mm = 6.0;  // holes overlap
  EXPECT_THROW(MakeCombustorScene(options), Error);
  options = FastOptions();
  options.num_swirlers = 0;
  EXPECT_THROW(MakeCombustorScene(options), Error);
}

}  // namespace
}  // namespace anchorloc
