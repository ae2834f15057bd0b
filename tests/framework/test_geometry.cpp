// priorlab/geometry.h: the oriented-box test env_sumo judges collisions by, against hand-worked
// cases.
#include <gtest/gtest.h>

#include <cmath>

#include "priorlab/geometry.h"
#include "stages/scene_trace.h"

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

// stages/scene_trace.h: the vehicle ahead on the ego's path, as `demos evaluate --scene-trace`
// reports it, on hand-built scenes: a straight road and a ring of radius 50 m, where a leader 20 m
// ahead along the arc sits 4 m off the ego's heading line, so a straight-ahead test would miss it.
namespace {
priorlab::VehicleState vehicle(const std::string& id, double x, double y, double heading, double speed) {
  priorlab::VehicleState v;
  v.id = id, v.x = x, v.y = y, v.heading = heading, v.speed = speed, v.length = 4.0, v.width = 1.8;
  return v;
}
}  // namespace

TEST(SceneTrace, TheLeaderIsTheNearestVehicleAheadInTheEgosLaneOnAStraightRoad) {
  priorlab::Scene scene;
  scene.lists["ego_path"] = {0, 0, 200, 0};
  scene.ego = vehicle("ego", 50, 0, 0, 8);
  scene.others = {vehicle("behind", 40, 0, 0, 9),              // behind: never a leader
                  vehicle("other_lane", 60, 3.2, 0, 2),        // the next lane
                  vehicle("far", 90, 0.3, 0, 5),               // ahead, in the lane
                  vehicle("near", 70, -0.4, 0.1, 5),           // nearer, in the lane
                  vehicle("crossing", 65, 0.5, M_PI / 2, 6)};  // crossing the path, moving
  const priorlab::LeaderAhead l = priorlab::leader_ahead(scene);
  ASSERT_TRUE(l.found);
  EXPECT_EQ(l.id, "near");
  EXPECT_NEAR(l.gap_m, (70 - 2) - (50 + 2), 1e-9);  // its rear to the ego's front
  EXPECT_NEAR(l.speed_mps, 5 * std::cos(0.1), 1e-9);
  EXPECT_NEAR(l.closing_mps, 8 - 5 * std::cos(0.1), 1e-9);
  // A standing vehicle across the path is a leader (a queue's tail, turned), a moving one is not.
  scene.others = {vehicle("crossing", 65, 0.5, M_PI / 2, 0.0)};
  EXPECT_EQ(priorlab::leader_ahead(scene).id, "crossing");
  scene.others = {vehicle("other_lane", 60, 3.2, 0, 2)};
  EXPECT_FALSE(priorlab::leader_ahead(scene).found);
  // Beyond the horizon: none.
  scene.others = {vehicle("far", 150, 0, 0, 2)};
  EXPECT_FALSE(priorlab::leader_ahead(scene, 1.6, 80).found);
}

TEST(SceneTrace, OnARingTheLeaderIsFoundAlongTheArcAndPlacesFollowTheFacts) {
  priorlab::Scene scene;
  const double r = 50;
  std::vector<double> path;
  for (int i = 0; i <= 360; ++i) {  // counter-clockwise from (50, 0)
    const double a = i * M_PI / 180;
    path.push_back(r * std::cos(a));
    path.push_back(r * std::sin(a));
  }
  scene.lists["ego_path"] = path;
  auto on_ring = [&](const std::string& id, double arc, double radius, double speed) {
    const double a = arc / r;
    return vehicle(id, radius * std::cos(a), radius * std::sin(a), a + M_PI / 2, speed);
  };
  scene.ego = on_ring("ego", 10, r, 9);
  scene.others = {on_ring("inner_lane", 18, r - 3.2, 4), on_ring("leader", 30, r, 4)};
  const priorlab::LeaderAhead l = priorlab::leader_ahead(scene);
  ASSERT_TRUE(l.found);
  EXPECT_EQ(l.id, "leader");
  // 20 m of arc between the centres, less the two half lengths, within the polyline's chords.
  EXPECT_NEAR(l.gap_m, 20 - 4, 0.05);
  EXPECT_NEAR(l.closing_mps, 5, 0.01);
  scene.facts = {{"yield_line_s", 5}, {"merge_s", 8}, {"ring_exit_s", 200}};
  EXPECT_EQ(priorlab::place_on_path(scene, 2), "approach");
  EXPECT_EQ(priorlab::place_on_path(scene, 6), "entry");
  EXPECT_EQ(priorlab::place_on_path(scene, 100), "ring");
  EXPECT_EQ(priorlab::place_on_path(scene, 250), "after");
  scene.facts.clear();
  EXPECT_EQ(priorlab::place_on_path(scene, 6), "");
  // A scene without the path is refused, naming what is missing.
  scene.lists.clear();
  try {
    priorlab::leader_ahead(scene);
    FAIL() << "no ego_path accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("\"ego_path\""), std::string::npos) << e.what();
  }
}
