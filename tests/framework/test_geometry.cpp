// priorlab/geometry.h: the oriented-box test env_sumo judges collisions by, against hand-worked
// cases.
#include <gtest/gtest.h>

#include <cmath>

#include "priorlab/geometry.h"

using priorlab::geometry::OrientedBox;
using priorlab::geometry::overlap;
using priorlab::geometry::Vec2;

TEST(Geometry, CornersOfARotatedBox) {
  // 4 x 2 at (10, 5) turned a quarter left: its front points to +y.
  OrientedBox b(10, 5, M_PI / 2, 4, 2);
  auto c = b.corners();
  EXPECT_NEAR(c[0].x(), 9, 1e-12);  // front-left: 2 up, 1 to the left (-x)
  EXPECT_NEAR(c[0].y(), 7, 1e-12);
  EXPECT_NEAR(c[1].x(), 9, 1e-12);  // rear-left
  EXPECT_NEAR(c[1].y(), 3, 1e-12);
  EXPECT_NEAR(c[2].x(), 11, 1e-12);  // rear-right
  EXPECT_NEAR(c[2].y(), 3, 1e-12);
  EXPECT_NEAR(c[3].x(), 11, 1e-12);  // front-right
  EXPECT_NEAR(c[3].y(), 7, 1e-12);
}

TEST(Geometry, AxisAlignedBoxesOverlapOnlyWhenTheirExtentsDo) {
  OrientedBox a(0, 0, 0, 4, 2);
  EXPECT_TRUE(overlap(a, OrientedBox(3.9, 0, 0, 4, 2)));   // 0.1 m of bumper in common
  EXPECT_FALSE(overlap(a, OrientedBox(4.1, 0, 0, 4, 2)));  // 0.1 m apart
  EXPECT_TRUE(overlap(a, OrientedBox(0, 1.9, 0, 4, 2)));
  EXPECT_FALSE(overlap(a, OrientedBox(0, 2.1, 0, 4, 2)));
}

TEST(Geometry, TheSeparatingAxisOfARotatedBoxDecides) {
  // A 2 x 2 box turned 45 degrees reaches sqrt(2) from its centre along x. Beside a 2 x 2 box at
  // the origin (reaching 1), centres 2.3 apart are 0.114 m from touching on x ...
  const double reach = 1 + std::sqrt(2.0);
  OrientedBox a(0, 0, 0, 2, 2);
  EXPECT_TRUE(overlap(a, OrientedBox(reach - 0.01, 0, M_PI / 4, 2, 2)));
  EXPECT_FALSE(overlap(a, OrientedBox(reach + 0.01, 0, M_PI / 4, 2, 2)));
  // Diagonally, at (d, d): on the turned box's own axis (45 degrees) the centres are d sqrt(2)
  // apart and the extents 1 (its own) and sqrt(2) (the straight box's corner): they separate
  // there once d sqrt(2) > 1 + sqrt(2), long before the x and y axes would (d > 1 + sqrt(2)).
  const double d = (1 + std::sqrt(2.0) + 0.01) / std::sqrt(2.0);
  EXPECT_FALSE(overlap(a, OrientedBox(d, d, M_PI / 4, 2, 2)));
  const double e = (1 + std::sqrt(2.0) - 0.01) / std::sqrt(2.0);
  EXPECT_TRUE(overlap(a, OrientedBox(e, e, M_PI / 4, 2, 2)));
  EXPECT_EQ(overlap(a, OrientedBox(d, d, M_PI / 4, 2, 2)), overlap(OrientedBox(d, d, M_PI / 4, 2, 2), a));
}

TEST(Geometry, CrossIsPositiveToTheLeft) {
  EXPECT_DOUBLE_EQ(priorlab::geometry::cross(Vec2(1, 0), Vec2(0, 2)), 2.0);
  EXPECT_DOUBLE_EQ(priorlab::geometry::cross(Vec2(1, 0), Vec2(0, -2)), -2.0);
}
