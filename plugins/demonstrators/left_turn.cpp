#include "left_turn.h"

#include <algorithm>
#include <cmath>

namespace priorlab::demonstrators {

LeftTurnConfig LeftTurnConfig::defaults(bool aggressive) {
  LeftTurnConfig c;
  c.aggressive = aggressive;
  if (!aggressive) {
    c.gap_s = 3.0;
    c.gap_behind_s = 1.0;
    c.cruise = 8.0;
    c.approach_speed = 6.0;
    c.min_wait_s = 1.5;
    c.patience_s = 0.5;
  }
  return c;
}

LeftTurnConfig LeftTurnConfig::from_json(const nlohmann::json& j, bool aggressive) {
  LeftTurnConfig c = defaults(aggressive);
  c.gap_s = config_number(j, "gap_s", c.gap_s);
  c.gap_behind_s = config_number(j, "gap_behind_s", c.gap_behind_s);
  c.cruise = config_number(j, "cruise_speed", c.cruise);
  c.approach_speed = config_number(j, "approach_speed", c.approach_speed);
  c.creep_speed = config_number(j, "creep_speed", c.creep_speed);
  c.entry_speed = config_number(j, "entry_speed", c.entry_speed);
  c.creep_distance_m = config_number(j, "creep_distance_m", c.creep_distance_m);
  c.stop_margin_m = config_number(j, "stop_margin_m", c.stop_margin_m);
  c.min_wait_s = config_number(j, "min_wait_s", c.min_wait_s);
  c.patience_s = config_number(j, "patience_s", c.patience_s);
  c.edge_gap_s = config_number(j, "edge_gap_s", c.edge_gap_s);
  c.edge_gap_behind_s = config_number(j, "edge_gap_behind_s", c.edge_gap_behind_s);
  c.clear_after_m = config_number(j, "clear_after_m", c.clear_after_m);
  c.key_interval_steps = static_cast<int>(config_number(j, "key_interval_steps", c.key_interval_steps));
  return c;
}

std::string LeftTurnConfig::schema(bool aggressive) {
  LeftTurnConfig c = defaults(aggressive);
  auto number = [](double def, double min, double max, const char* text) {
    return nlohmann::json{
        {"type", "number"}, {"minimum", min}, {"maximum", max}, {"default", def}, {"description", text}};
  };
  nlohmann::json props = {
      {"gap_s", number(c.gap_s, 0, 10,
                       "s a main-road vehicle may at least arrive after the ego has cleared its path")},
      {"gap_behind_s",
       number(c.gap_behind_s, 0, 10, "s the ego passes at least behind a vehicle that has crossed")},
      {"cruise_speed", number(c.cruise, 2, 10, "m/s target through the junction and after")},
      {"approach_speed", number(c.approach_speed, 2, 10, "m/s towards the junction while it is not clear")},
      {"clear_after_m", number(c.clear_after_m, 0, 60, "m into the westbound lane the gap check covers")},
      {"key_interval_steps",
       {{"type", "integer"},
        {"minimum", 1},
        {"maximum", 20},
        {"default", c.key_interval_steps},
        {"description",
         "at most one speed key per this many environment steps (0.1 s in env_sumo; human pace)"}}}};
  props["creep_speed"] = number(c.creep_speed, 0, 10, "m/s creeping into the junction while not clear");
  props["creep_distance_m"] =
      number(c.creep_distance_m, 0, 6, "m past the stop line the ego creeps to (short of the first lane)");
  if (aggressive) {
    props["entry_speed"] =
        number(c.entry_speed, 2, 10, "m/s at most before it is committed, while the way is clear");
  } else {
    props["stop_margin_m"] = number(c.stop_margin_m, 0, 10, "m before the stop line the ego stops");
    props["min_wait_s"] = number(c.min_wait_s, 0, 20, "s standing at the line, looking, before going");
    props["patience_s"] =
        number(c.patience_s, 0, 40, "s more at the line without a gap before it edges forward (0: never)");
    props["edge_gap_s"] = number(c.edge_gap_s, 0, 10, "gap_s once it is edging forward");
    props["edge_gap_behind_s"] = number(c.edge_gap_behind_s, 0, 10, "gap_behind_s once it is edging forward");
  }
  nlohmann::json schema = {{"$schema", "http://json-schema.org/draft-07/schema#"},
                           {"title", aggressive ? "left_turn_aggressive" : "left_turn_conservative"},
                           {"type", "object"},
                           {"additionalProperties", false},
                           {"properties", props}};
  return schema.dump();
}

LeftTurnDemonstrator::LeftTurnDemonstrator(const LeftTurnConfig& config, double step_seconds)
    : DrivingDemonstrator(config.key_interval_steps, step_seconds), config_(config) {}

void LeftTurnDemonstrator::begin_episode(const Scene& scene) {
  DrivingDemonstrator::begin_episode(scene);
  phase_ = Phase::approach;
  waited_steps_ = 0;
  total_wait_steps_ = 0;
  edged_ = false;
}

std::string LeftTurnDemonstrator::debug() const {
  std::string out = phase_ == Phase::approach ? "approach"
                    : phase_ == Phase::wait   ? "wait"
                    : phase_ == Phase::edge   ? "edge"
                                              : "go";
  if (last_conflict_.found)
    out +=
        " conflict " + last_conflict_.id + " at +" + std::to_string(last_conflict_.time).substr(0, 4) + " s";
  return out;
}

bool LeftTurnDemonstrator::act(const void*, const Scene& scene, float* action) {
  observe(scene);
  const Path& path = left_turn_path();
  double s = 0, d = 0;
  locate(scene, path, &s, &d);
  double desired = config_.cruise;

  // Traffic appears anywhere on the main road (random depart positions), so the decision is
  // taken again every step until the ego is committed: creep_distance_m into the junction
  // (creeping, both styles) or 1 m past the stop line (conservative, from its stop).
  const bool creeping = config_.aggressive || phase_ == Phase::edge || edged_;
  const double commit = kLeftTurnStopLine + (creeping ? config_.creep_distance_m - 0.5 : 1.0);
  if (phase_ != Phase::go || s < commit) {
    GoCheck check;
    check.cruise = config_.cruise;
    check.gap_front_s = creeping && !config_.aggressive ? config_.edge_gap_s : config_.gap_s;
    check.gap_back_s = creeping && !config_.aggressive ? config_.edge_gap_behind_s : config_.gap_behind_s;
    check.s_end = kLeftTurnMergeEnd + config_.clear_after_m;
    // A main-road vehicle seen braking hard yields to the ego: the aggressive driver counts on
    // it, the conservative one only once it is edging forward.
    check.trust_braking = config_.aggressive || creeping;
    // Traffic that never crosses the ego's path: the minor road beside and behind it (SC, its
    // right turn :C_2) and the eastbound road beyond the junction (CE). A right-turner
    // predicted straight along its heading would otherwise seem to cut across the ego.
    check.ignore = [](const VehicleState& v, double) {
      return v.road == "SC" || v.road == ":C_2" || v.road == "CE";
    };
    last_conflict_ = predict_conflict(scene, path, s, check);
    const bool clear = !last_conflict_.found;
    // Creeping over the stop line towards creep_distance_m, short of the first main-road lane.
    auto creep = [&] {
      double line = kLeftTurnStopLine + config_.creep_distance_m;
      double near_line = kLeftTurnStopLine - 6.0;
      return s < near_line
                 ? std::min(config_.approach_speed, std::max(config_.creep_speed, stopping_speed(line - s)))
                 : std::min(config_.creep_speed, stopping_speed(line - s, 1.0));
    };
    if (config_.aggressive) {
      if (clear) {
        if (s > commit) phase_ = Phase::go;
        // Not yet committed: at most the entry speed, from which it can still stop.
        if (phase_ != Phase::go) desired = std::min(desired, config_.entry_speed);
      } else {
        phase_ = Phase::approach;
        desired = creep();
      }
    } else {
      double line = kLeftTurnStopLine - config_.stop_margin_m;
      if (phase_ == Phase::go && !clear) {
        // Not committed yet and the gap closed: stop again (behind the line if still there).
        phase_ = creeping ? Phase::edge : Phase::wait;
        waited_steps_ = 0;
      }
      if (phase_ == Phase::approach && scene.ego.speed < 0.3 && line - s < 3.0) phase_ = Phase::wait;
      if (phase_ == Phase::wait) {
        ++waited_steps_;
        ++total_wait_steps_;
        if (clear && waited_steps_ * dt_ >= config_.min_wait_s) {
          phase_ = Phase::go;
        } else if (config_.patience_s > 0 &&
                   total_wait_steps_ * dt_ >= config_.min_wait_s + config_.patience_s) {
          // No acceptable gap in all that time (saturated main road): edge forward over the
          // line so that the main-road traffic sees it and lets it in.
          phase_ = Phase::edge;
          edged_ = true;
        }
      } else if (phase_ == Phase::edge && clear) {
        phase_ = Phase::go;
      }
      if (phase_ == Phase::edge)
        desired = creep();
      else if (phase_ != Phase::go)
        desired = std::min(config_.approach_speed, stopping_speed(line - s, 2.0));
    }
  }
  desired = std::min(desired, follow_speed(scene, path, s, d, 2.0));
  key_towards(desired);
  driver_.action(action);
  return true;
}

}  // namespace priorlab::demonstrators
