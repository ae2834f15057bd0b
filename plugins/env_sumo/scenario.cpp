#include "scenario.h"

namespace priorlab::env_sumo {
namespace {

Scenario make_left_turn() {
  Scenario s;
  s.name = "left_turn";
  // Networks: networks/left_turn.{nod,edg,con}.xml, the reference's geometry. SC is the minor
  // south approach (54.23 m), CW the westbound main road (65 m). The ego starts 40 m into SC on
  // its left-turn lane (the reference's mission) and its goal is the end of CW (the mission's
  // "max" offset): 14.2 + 17.5 + 65 = 96.7 m of path. The goal sits 1 m short of the lane's end,
  // where SUMO would take the ego out of the network.
  s.ego_route = {"SC", "CW"};
  s.ego_depart_lane = 1;
  s.ego_depart_pos = 40.0;
  s.conflict_edge = "SC";
  s.goal_edge = "CW";
  s.goal_pos = 64.0;
  s.warmup_s = 15.0;
  s.time_limit_s = 40.0;
  s.driver_types = 4;
  // The reference's five flows; westbound traffic arrives at the end of its lane, the others at
  // a random position of their last edge (its route file's arrivalPos).
  s.routes = {{"we0", {"WC", "CE"}, 0, 0, "random"},
              {"we1", {"WC", "CE"}, 1, 1, "random"},
              {"ew0", {"EC", "CW"}, 0, 0, "max"},
              {"ew1", {"EC", "CW"}, 1, 1, "max"},
              {"se0", {"SC", "CE"}, 0, 0, "random"}};
  s.release_period_s = 144.0;
  s.top_view_m = 100.0;
  return s;
}

Scenario make_roundabout() {
  Scenario s;
  s.name = "roundabout";
  // The reference's geometry: a two-lane ring (counter-clockwise, quarters of 65.4 m) and short
  // single-lane arms (E 16.3 m, N 11.8 m, W 17.7 m, S 14.1 m). The ego starts 1 m into the east
  // arm, meets the ring 15 m later and leaves by the south arm after three quarters of a lap;
  // its goal is the end of S_out (1 m short, as in the left turn): about 250 m of path.
  s.ego_route = {"E_in", "RE_RN", "RN_RW", "RW_RS", "S_out"};
  s.ego_depart_lane = 0;
  s.ego_depart_pos = 1.0;
  s.conflict_edge = "E_in";
  s.goal_edge = "S_out";
  s.goal_pos = 13.05;
  s.warmup_s = 30.0;
  s.time_limit_s = 60.0;
  s.driver_types = 6;
  const char* arms[] = {"E", "N", "W", "S"};
  const char* ring[] = {"RE_RN", "RN_RW", "RW_RS", "RS_RE"};
  // The reference's flows: from the south, west and north arms (not the east arm, where the ego
  // enters) to each other arm, counter-clockwise round the ring.
  for (int from : {3, 2, 1}) {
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
  // And one that starts on the ring's inner lane just past the ego's arm (the reference's
  // east-EN lane 1) and leaves by the south arm, as the ego does.
  s.routes.push_back({"ring1", {"RE_RN", "RN_RW", "RW_RS", "S_out"}, 1, 0, "random"});
  s.release_period_s = 216.0;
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

}  // namespace priorlab::env_sumo
