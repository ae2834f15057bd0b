// The two urban driving scenarios of the paper (Sec. V-A, Fig. 2): their road networks, the
// ego's start, route and goal, the traffic routes, and the episode timing. Units: m, s.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace priorlab::env_sumo {

// One traffic route of a scenario: the edges, the lane vehicles depart on and where on the last
// edge they arrive (SUMO's arrivalPos: "random" or "max"; the reference's routes say which).
struct TrafficRoute {
  std::string id;
  std::vector<std::string> edges;
  int depart_lane = 0;
  int arrival_lane = 0;
  std::string arrival_pos = "random";
};

struct Scenario {
  std::string name;
  std::vector<std::string> ego_route;  // edges
  int ego_depart_lane = 0;
  double ego_depart_pos = 0;  // m along the first edge (front bumper)
  std::string conflict_edge;  // the ego enters the conflict zone at this edge's end
  std::string goal_edge;
  double goal_pos = 0;      // m along goal_edge: reaching it (or the route's end) is success
  double warmup_s = 0;      // traffic runs this long before the ego is inserted
  double time_limit_s = 0;  // episode cap (truncation)
  int driver_types = 0;     // vTypes mixed in each flow
  std::vector<TrafficRoute> routes;
  double vehicles_per_hour = 100;  // per route
  // The reference population (docs/reference/paper.md, Traffic population): one vehicle per
  // (route, driver type) at t = 0 and again every release_period_s (the flow's 100 veh/h split
  // over the types).
  double release_period_s = 0;
  double top_view_m = 0;  // width of the people's top view, m
  // The task's part of the scene that the drivers written for this scenario read (README,
  // "Scene"), so that they hard-code nothing of its network: the centre line of the ego's lanes
  // as a polyline (x0, y0, x1, y1, ...), arc lengths along it, the ring's shape, roads by role.
  std::vector<double> ego_path;
  std::map<std::string, double> facts;
  std::map<std::string, std::vector<std::string>> names;
};

// nullptr when the name is unknown.
const Scenario* find_scenario(const std::string& name);

inline constexpr int kTrainFlows = 20;
inline constexpr int kTestFlows = 50;
inline constexpr double kStepSeconds = 0.1;

}  // namespace priorlab::env_sumo
