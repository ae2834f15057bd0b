#include "scenario.h"

#include <cmath>

#include "priorlab/geometry.h"

namespace priorlab::env_sumo {
namespace {

using geometry::Polyline;
using geometry::Vec2;

std::vector<Vec2> ring_arc(double radius, double from_deg, double to_deg, double step_deg) {
  std::vector<Vec2> out;
  int n = static_cast<int>(std::ceil((to_deg - from_deg) / step_deg));
  for (int i = 0; i <= n; ++i) {
    double a = (from_deg + (to_deg - from_deg) * i / n) * M_PI / 180.0;
    out.emplace_back(radius * std::cos(a), radius * std::sin(a));
  }
  return out;
}

// The ego's path on the left turn: SC_1 from the ego's start, its connection :C_3_0 to CW's
// lane 0, and CW_0 to its end (the network's lane shapes, to the centimetre).
void add_left_turn_map(Scenario& s) {
  const Polyline path({{1.60, -64.63},
                       {1.60, -10.40},
                       {1.25, -3.75},
                       {0.20, 1.00},
                       {-1.55, 3.85},
                       {-4.00, 4.80},
                       {-69.00, 4.80}});
  s.ego_path = path.flat();
  s.facts["yield_line_s"] = 54.23;                // SC's end: the stop line
  s.facts["merge_s"] = path.s_of({-4.00, 4.80});  // CW's start
  // Traffic that never crosses the ego's path: the minor road beside and behind it (SC, its
  // right turn :C_2) and the eastbound road beyond the junction (CE).
  s.names["roads_clear_of_path"] = {"SC", ":C_2", "CE"};
}

// The ego's path in the roundabout, round the ring's outer lane, and the ring's roads.
void add_roundabout_map(Scenario& s) {
  constexpr double outer_radius = 52.0;
  // E_in_0, then :RE_0_0 (the entry onto ring lane 0).
  std::vector<Vec2> p = {{73.62, 1.60}, {57.29, 1.60}, {55.02, 1.93}, {53.29, 2.93}, {52.12, 4.60}};
  // Ring lane 0 from the entry (51.49, 6.94) at 7.68 degrees to the exit (-6.94, -51.49) at
  // 262.32 degrees, counter-clockwise.
  for (const Vec2& q : ring_arc(outer_radius, 7.68, 262.32, 2.5)) p.push_back(q);
  // :RS_2_0 (the outer lane's exit), S_out_0.
  for (const Vec2& q :
       std::vector<Vec2>{{-4.60, -52.12}, {-2.93, -53.29}, {-1.93, -55.02}, {-1.60, -57.29}, {-1.60, -71.34}})
    p.push_back(q);
  const Polyline path(std::move(p));
  s.ego_path = path.flat();
  s.facts["yield_line_s"] = 16.33;                      // E_in's end: the entry line
  s.facts["merge_s"] = path.s_of({51.49, 6.94});        // where the path joins the ring
  s.facts["ring_exit_s"] = path.s_of({-6.94, -51.49});  // where it leaves it (:RS_2_0)
  // The ring: centre, lane-centre radii (lane 0 outer, lane 1 inner), lane width, and the angle
  // of the exit just before the ego's entry (E_out), counter-clockwise from +x.
  s.facts["ring_centre_x"] = 0.0;
  s.facts["ring_centre_y"] = 0.0;
  s.facts["ring_outer_radius"] = outer_radius;
  s.facts["ring_inner_radius"] = 48.8;
  s.facts["lane_width"] = 3.2;
  s.facts["ring_previous_exit_angle"] = -0.13;
  // The ring's edges and the ring junctions' through lanes (outer and inner); the arms towards
  // the ring and the junctions' entry lanes; the arms away from it.
  s.names["ring_roads"] = {"RE_RN", "RN_RW", "RW_RS", "RS_RE", ":RE_3", ":RE_5",
                           ":RN_3", ":RN_5", ":RS_3", ":RS_5", ":RW_1", ":RW_3"};
  s.names["entry_roads"] = {"E_in", "N_in", "W_in", "S_in", ":RE_0", ":RN_0", ":RS_0", ":RW_4"};
  s.names["exit_roads"] = {"E_out", "N_out", "W_out", "S_out"};
}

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
  add_left_turn_map(s);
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
  add_roundabout_map(s);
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
