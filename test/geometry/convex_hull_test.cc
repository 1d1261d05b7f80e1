#include "geometry/convex_hull.h"

#include <random>

#include <gtest/gtest.h>

namespace anchorloc {
namespace {

TEST(ConvexHull, SquareWithInnerAndEdgePointsKeepsItsCorners) {
  // The corners, the centre, an edge midpoint and a duplicate corner.
  const std::vector<Eigen::Vector2d> hull =
      ConvexHull({{1, 1}, {0, 0}, {0.5, 0.5}, {1, 0}, {0, 1}, {0.5, 0}, {1, 1}});
  ASSERT_EQ(hull.size(), 4u);
  // Counter-clockwise from the lowest-x, lowest-y corner.
  EXPECT_EQ(hull[0], Eigen::Vector2d(0, 0));
  EXPECT_EQ(hull[1], Eigen::Vector2d(1, 0));
  EXPECT_EQ(hull[2], Eigen::Vector2d(1, 1));
  EXPECT_EQ(hull[3], Eigen::Vector2d(0, 1));
}

TEST(ConvexHull, DegenerateSetsGiveTheirExtremes) {
  EXPECT_TRUE(ConvexHull({}).empty());
  EXPECT_EQ(ConvexHull({{2, 3}, {2, 3}}).size(), 1u);
  const std::vector<Eigen::Vector2d> line = ConvexHull({{0, 0}, {2, 2}, {1, 1}, {3, 3}});
  ASSERT_EQ(line.size(), 2u);
  EXPECT_EQ(line[0], Eigen::Vector2d(0, 0));
  EXPECT_EQ(line[1], Eigen::Vector2d(3, 3));
  EXPECT_FALSE(InConvexPolygon(line, {1, 1}));
}

TEST(ConvexHull, RandomPointsLieInTheirHullAndPointsBeyondDoNot) {
  // 200 points of the unit disc (seed 5); points at radius 1.5 are outside.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Vector2d> points;
  while (points.size() < 200) {
    const Eigen::Vector2d point(uniform(rng), uniform(rng));
    if (point.norm() <= 1.0) points.push_back(point);
  }
  const std::vector<Eigen::Vector2d> hull = ConvexHull(points);
  ASSERT_GE(hull.size(), 3u);
  for (const Eigen::Vector2d& point : points) EXPECT_TRUE(InConvexPolygon(hull, point));
  for (int k = 0; k < 16; ++k) {
    const double angle = k * M_PI / 8.0;
    EXPECT_FALSE(InConvexPolygon(hull, 1.5 * Eigen::Vector2d(std::cos(angle), std::sin(angle))));
  }
  EXPECT_TRUE(InConvexPolygon(hull, Eigen::Vector2d::Zero()));
}

}  // namespace
}  // namespace anchorloc
