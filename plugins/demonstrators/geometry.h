// Geometry the scripted drivers reason with: the ego's path as a polyline (arc length s along
// it, signed lateral offset d, positive to the left), oriented boxes, and constant-speed
// predictions of the other vehicles (straight on, or round the ring in the roundabout).
// Units: m, s, rad (counter-clockwise from +x), world frame of the SUMO network.
//
// The paths are those of plugins/env_sumo's networks (left_turn SC_1 -> :C_3_0 -> CW_0;
// roundabout E_in -> ring lane 0 -> S_out); tests/plugins/demonstrators checks that an ego
// driven by env_sumo on empty roads stays on them.
#pragma once

#include <string>
#include <vector>

#include "priorlab/environment.h"
#include "priorlab/geometry.h"

namespace priorlab::demonstrators {

using Vec2 = geometry::Vec2;
// An oriented box: centre, heading, length along the heading, width across (env_sumo's
// collision box and test, priorlab/geometry.h).
using Box = geometry::OrientedBox;

struct Pose {
  Vec2 position = Vec2::Zero();
  double heading = 0;
};

class Path {
 public:
  Path() = default;
  explicit Path(std::vector<Vec2> points);
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  Pose at(double s) const;  // clamped to the ends
  // Projection of a point: arc length of the nearest point and the signed lateral offset.
  void project(const Vec2& point, double* s, double* d) const;
  const std::vector<Vec2>& points() const { return points_; }

 private:
  std::vector<Vec2> points_;
  std::vector<double> s_;
};

// left_turn: from the start of SC's left-turn lane (1.6, -64.63) to the end of CW's lane 0
// (-69, 4.8). Stop line (end of SC, the conflict zone's edge) at s = 54.23; CW starts at
// s = kLeftTurnMergeEnd (about 71.7).
const Path& left_turn_path();
inline constexpr double kLeftTurnStopLine = 54.23;
extern const double kLeftTurnMergeEnd;  // s where the path joins CW (-4, 4.8)
// roundabout: from the start of E_in (73.62, 1.6) round the ring's outer lane to S_out's end
// (-1.6, -71.34). Entry (end of E_in) at s = 16.33; the exit junction :RS_2_0 starts at
// s = kRoundaboutExit.
const Path& roundabout_path();
inline constexpr double kRoundaboutEntry = 16.33;
extern const double kRoundaboutRingStart;  // s where the path joins the ring (51.49, 6.94)
extern const double kRoundaboutExit;       // s where it leaves the ring (-6.94, -51.49)
// Lane centre radii of the ring (lane 0 outer, lane 1 inner).
inline constexpr double kRingOuterRadius = 52.0, kRingInnerRadius = 48.8, kLaneWidth = 3.2;
bool on_ring(const VehicleState& v);      // on a ring edge or a ring junction's through lane
bool is_entering(const VehicleState& v);  // on an arm towards the ring or an entry lane

// Where a vehicle will be after driving `distance` m (negative: where it was): straight on
// along its heading, or, on the ring, round the centre (0, 0) at its radius (counter-clockwise).
Box predict(const VehicleState& v, double distance, bool ring_model);
Box box_of(const VehicleState& v);

}  // namespace priorlab::demonstrators
