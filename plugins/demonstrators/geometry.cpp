#include "geometry.h"

#include <algorithm>
#include <cmath>

namespace priorlab::demonstrators {

Pose pose_at(const Path& path, double s) {
  Pose p;
  path.at(s, &p.position, &p.heading);
  return p;
}

Path path_of(const Scene& scene, const std::string& reader) {
  const std::vector<double>& xy = scene.list("ego_path", reader);
  if (xy.size() < 4 || xy.size() % 2 != 0)
    throw UserError(reader + ": the scene's \"ego_path\" must be x0, y0, x1, y1, ... of at least two points");
  return Path::from_flat(xy);
}

RoadSet roads_of(const Scene& scene, const std::string& key, const std::string& reader) {
  const std::vector<std::string>& ids = scene.names_of(key, reader);
  return {std::set<std::string>(ids.begin(), ids.end())};
}

Ring Ring::of(const Scene& scene, const std::string& reader) {
  Ring r;
  r.centre = {scene.fact("ring_centre_x", reader), scene.fact("ring_centre_y", reader)};
  r.inner_radius = scene.fact("ring_inner_radius", reader);
  r.outer_radius = scene.fact("ring_outer_radius", reader);
  r.lane_width = scene.fact("lane_width", reader);
  r.previous_exit_angle = scene.fact("ring_previous_exit_angle", reader);
  r.ring_roads = roads_of(scene, "ring_roads", reader);
  r.entry_roads = roads_of(scene, "entry_roads", reader);
  r.exit_roads = roads_of(scene, "exit_roads", reader);
  return r;
}

double Ring::radius_of(const VehicleState& v) const { return std::hypot(v.x - centre.x(), v.y - centre.y()); }

double Ring::angle_of(const VehicleState& v) const { return std::atan2(v.y - centre.y(), v.x - centre.x()); }

bool Ring::on_inner_lane(const VehicleState& v) const {
  return radius_of(v) < 0.5 * (inner_radius + outer_radius);
}

bool Ring::on_ring(const VehicleState& v) const {
  if (ring_roads.contains(v.road)) return true;
  // A vehicle whose road SUMO did not report: by position, within the ring's annulus.
  const double rad = radius_of(v);
  return v.road.empty() && rad > inner_radius - 2.5 && rad < outer_radius + 2.5;
}

bool Ring::is_entering(const VehicleState& v) const { return entry_roads.contains(v.road); }

bool Ring::on_arm(const VehicleState& v) const { return is_entering(v) || exit_roads.contains(v.road); }

Box box_of(const VehicleState& v) { return {v.x, v.y, v.heading, v.length, v.width}; }

Box predict(const VehicleState& v, double distance, const Ring* ring) {
  Box b = box_of(v);
  if (ring) {
    const double r = std::max(1.0, ring->radius_of(v));
    const double a = ring->angle_of(v) + distance / r;
    b.centre = ring->centre + r * geometry::forward_of(a);
    b.heading = a + M_PI / 2;
  } else {
    b.centre += distance * geometry::forward_of(v.heading);
  }
  return b;
}

}  // namespace priorlab::demonstrators
