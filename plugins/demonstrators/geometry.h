// Geometry the scripted drivers reason with: the ego's path and the task's map as the
// environment publishes them in the scene (Scene::lists, facts and names; env_sumo's README,
// "Scene"), oriented boxes, and constant-speed predictions of the other vehicles (straight on,
// or round a roundabout's ring). Units: m, s, rad (counter-clockwise from +x), the
// environment's world frame. Nothing here knows a network: tests/plugins/demonstrators checks
// that an ego driven by env_sumo on empty roads stays on the published path.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "priorlab/environment.h"
#include "priorlab/geometry.h"

namespace priorlab::demonstrators {

using Vec2 = geometry::Vec2;
// An oriented box: centre, heading, length along the heading, width across (env_sumo's
// collision box and test, priorlab/geometry.h).
using Box = geometry::OrientedBox;
// The ego's path: arc length s along it, signed lateral offset d, positive to the left.
using Path = geometry::Polyline;

struct Pose {
  Vec2 position = Vec2::Zero();
  double heading = 0;
};
Pose pose_at(const Path& path, double s);  // clamped to the ends

// The scene's "ego_path", or UserError naming the reader.
Path path_of(const Scene& scene, const std::string& reader);

// Roads (edge ids) of one role, from a list of the scene's names.
struct RoadSet {
  std::set<std::string> ids;
  bool contains(const std::string& road) const { return ids.count(road) > 0; }
};
RoadSet roads_of(const Scene& scene, const std::string& key, const std::string& reader);

// A roundabout's ring as its environment publishes it: centre, lane-centre radii (lane 0 outer,
// lane 1 inner), lane width, the angle of the exit just before the ego's entry, and the roads
// on the ring, towards it (arms and entry lanes) and away from it.
struct Ring {
  Vec2 centre = Vec2::Zero();
  double inner_radius = 0, outer_radius = 0, lane_width = 0, previous_exit_angle = 0;
  RoadSet ring_roads, entry_roads, exit_roads;

  static Ring of(const Scene& scene, const std::string& reader);
  double radius_of(const VehicleState& v) const;
  double angle_of(const VehicleState& v) const;
  bool on_inner_lane(const VehicleState& v) const;  // nearer the inner lane's centre line
  bool on_ring(const VehicleState& v) const;        // on a ring road, or within the annulus unseen
  bool is_entering(const VehicleState& v) const;    // on an arm towards the ring or an entry lane
  bool on_arm(const VehicleState& v) const;         // entering, or on an arm away from the ring
};

// Where a vehicle will be after driving `distance` m (negative: where it was): straight on
// along its heading, or, given a ring, round its centre at its radius (counter-clockwise).
Box predict(const VehicleState& v, double distance, const Ring* ring);
Box box_of(const VehicleState& v);

}  // namespace priorlab::demonstrators
