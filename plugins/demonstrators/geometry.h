// Geometry the scripted drivers reason with: the ego's path as a polyline (arc length s along
// it, signed lateral offset d, positive to the left), oriented boxes, and constant-speed
// predictions of the other vehicles (straight on, or round the ring in the roundabout).
// Units: m, s, rad (counter-clockwise from +x), world frame of the SUMO network.
//
// The paths are those of plugins/env_sumo's networks (left_turn SC_1 -> :C_4_0 -> CW_0;
// roundabout E_in -> ring lane 0 -> S_out); tests/plugins/demonstrators checks that an ego
// driven by env_sumo on empty roads stays on them.
#pragma once

#include <string>
#include <vector>

#include "priorlab/environment.h"

namespace priorlab::demonstrators {

struct Vec2 {
  double x = 0, y = 0;
};

struct Pose {
  double x = 0, y = 0, heading = 0;
};

class Path {
 public:
  Path() = default;
  explicit Path(std::vector<Vec2> points);
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  Pose at(double s) const;  // clamped to the ends
  // Projection of a point: arc length of the nearest point and the signed lateral offset.
  void project(double x, double y, double* s, double* d) const;
  const std::vector<Vec2>& points() const { return points_; }

 private:
  std::vector<Vec2> points_;
  std::vector<double> s_;
};

// An oriented box: centre, heading, length along the heading, width across.
struct Box {
  double x = 0, y = 0, heading = 0, length = 5, width = 1.8;
};
bool boxes_overlap(const Box& a, const Box& b);

// left_turn: from the start of SC's left-turn lane (1.6, -64) to the end of CW's lane 0.
// Stop line (end of SC, the conflict zone's edge) at s = 53.6; CW starts at s = 75.59.
const Path& left_turn_path();
inline constexpr double kLeftTurnStopLine = 53.6;
inline constexpr double kLeftTurnMergeEnd = 75.59;
// roundabout: from the start of E_in (107, 1.6) round the ring's outer lane to S_out's end.
// Entry (end of E_in) at s = 49.91; the exit junction :RS_1_0 starts at s = kRoundaboutExit.
const Path& roundabout_path();
inline constexpr double kRoundaboutEntry = 49.91;
extern const double kRoundaboutRingStart;  // s where the path joins the ring (51.29, 6.94)
extern const double kRoundaboutExit;       // s where it leaves the ring (-6.94, -51.29)
inline constexpr double kRingOuterRadius = 51.8, kRingInnerRadius = 48.6, kLaneWidth = 3.2;
bool on_ring(const VehicleState& v);  // on a ring edge or a ring junction's through lane

// Where a vehicle will be after driving `distance` m (negative: where it was): straight on
// along its heading, or, on the ring, round the centre (0, 0) at its radius (counter-clockwise).
Box predict(const VehicleState& v, double distance, bool ring_model);
Box box_of(const VehicleState& v);

}  // namespace priorlab::demonstrators
