#include "scenario.h"

namespace priorlab::env_sumo {
namespace {

Scenario make_left_turn() {
  Scenario s;
  s.name = "left_turn";
  // Networks: networks/left_turn.{nod,edg,con}.xml. SC is the minor south approach (53.6 m),
  // CW the westbound main road (65.6 m). The ego starts 40 m into SC on its left-turn lane and
  // ends in CW's rightmost lane: 98 m of path.
  s.ego_route = {"SC", "CW"};
  s.ego_depart_lane = 1;
  s.ego_depart_pos = 40.0;
  s.conflict_edge = "SC";
  s.goal_edge = "CW";
  s.goal_pos = 62.0;
  s.warmup_s = 15.0;
  s.time_limit_s = 40.0;
  s.driver_types = 4;
  s.routes = {{"we0", {"WC", "CE"}, 0},
              {"we1", {"WC", "CE"}, 1},
              {"ew0", {"EC", "CW"}, 0},
              {"ew1", {"EC", "CW"}, 1},
              {"se0", {"SC", "CE"}, 0}};
  s.top_view_m = 100.0;
  return s;
}

Scenario make_roundabout() {
  Scenario s;
  s.name = "roundabout";
  // Ring of radius 47 m (counter-clockwise), arms 60 m node to node (50 m lanes). The ego enters from the east arm
  // and leaves by the south arm after three quarters of a lap (300 m of path).
  s.ego_route = {"E_in", "RE_RN", "RN_RW", "RW_RS", "S_out"};
  s.ego_depart_lane = 0;
  s.ego_depart_pos = 20.0;
  s.conflict_edge = "E_in";
  s.goal_edge = "S_out";
  s.goal_pos = 30.0;
  s.warmup_s = 30.0;
  s.time_limit_s = 60.0;
  s.driver_types = 6;
  const char* arms[] = {"E", "N", "W", "S"};
  const char* ring[] = {"RE_RN", "RN_RW", "RW_RS", "RS_RE"};
  // Every arm to every other arm, counter-clockwise round the ring.
  for (int from = 0; from < 4; ++from) {
    for (int k = 1; k < 4; ++k) {
      int to = (from + k) % 4;
      TrafficRoute r;
      r.id = std::string(arms[from]) + arms[to];
      r.edges.push_back(std::string(arms[from]) + "_in");
      for (int j = 0; j < k; ++j) r.edges.push_back(ring[(from + j) % 4]);
      r.edges.push_back(std::string(arms[to]) + "_out");
      s.routes.push_back(r);
    }
  }
  // A flow that starts on the ring's inner lane (north-west quarter) and leaves by the east arm.
  s.routes.push_back({"ring1", {"RN_RW", "RW_RS", "RS_RE", "E_out"}, 1});
  s.top_view_m = 170.0;
  return s;
}

}  // namespace

const Scenario* find_scenario(const std::string& name) {
  static const Scenario left_turn = make_left_turn();
  static const Scenario roundabout = make_roundabout();
  if (name == left_turn.name) return &left_turn;
  if (name == roundabout.name) return &roundabout;
  return nullptr;
}

std::vector<std::string> scenario_names() { return {"left_turn", "roundabout"}; }

}  // namespace priorlab::env_sumo
