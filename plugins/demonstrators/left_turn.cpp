#include "left_turn.h"

#include <algorithm>
#include <cmath>

namespace priorlab::demonstrators {

namespace {

// One style's table: the rows both styles have, with the style's defaults, then its own.
Parameters<LeftTurnConfig> left_turn_parameters(bool aggressive) {
  using C = LeftTurnConfig;
  const bool A = aggressive;
  Parameters<C> p(A ? "left_turn_aggressive" : "left_turn_conservative");
  p.number("gap_s", &C::gap_s, A ? 1.0 : 3.0, Range::between(0, 10),
           "s a main-road vehicle may at least arrive after the ego has cleared its path");
  p.number("gap_behind_s", &C::gap_behind_s, A ? 0.3 : 1.0, Range::between(0, 10),
           "s the ego passes at least behind a vehicle that has crossed");
  p.number("cruise_speed", &C::cruise, A ? 10.0 : 8.0, Range::between(2, 10),
           "m/s target through the junction and after");
  p.number("approach_speed", &C::approach_speed, 6.0, Range::between(2, 10),
           "m/s towards the junction while it is not clear");
  p.number("clear_after_m", &C::clear_after_m, 8.0, Range::between(0, 60),
           "m into the westbound lane the gap check covers");
  p.integer("key_interval_steps", &C::key_interval_steps, 3, Range::between(1, 20),
            "at most one speed key per this many environment steps (0.1 s in env_sumo; human pace)");
  p.number("creep_speed", &C::creep_speed, 2.0, Range::between(0, 10),
           "m/s creeping into the junction while not clear");
  p.number("creep_distance_m", &C::creep_distance_m, 2.5, Range::between(0, 6),
           "m past the stop line the ego creeps to (short of the first lane)");
  if (A) {
    p.number("entry_speed", &C::entry_speed, 8.0, Range::between(2, 10),
             "m/s at most before it is committed, while the way is clear");
  } else {
    p.number("stop_margin_m", &C::stop_margin_m, 1.0, Range::between(0, 10),
             "m before the stop line the ego stops");
    p.number("min_wait_s", &C::min_wait_s, 1.5, Range::between(0, 20),
             "s standing at the line, looking, before going");
    p.number("patience_s", &C::patience_s, 0.5, Range::between(0, 40),
             "s more at the line without a gap before it edges forward (0: never)");
    p.number("edge_gap_s", &C::edge_gap_s, 1.5, Range::between(0, 10), "gap_s once it is edging forward");
    p.number("edge_gap_behind_s", &C::edge_gap_behind_s, 0.5, Range::between(0, 10),
             "gap_behind_s once it is edging forward");
  }
  return p;
}

}  // namespace

const Parameters<LeftTurnConfig>& LeftTurnConfig::parameters(bool aggressive) {
  static const Parameters<LeftTurnConfig> tables[2] = {left_turn_parameters(false),
                                                       left_turn_parameters(true)};
  return tables[aggressive ? 1 : 0];
}

LeftTurnConfig LeftTurnConfig::from_json(const nlohmann::json& j, bool aggressive) {
  LeftTurnConfig c = parameters(aggressive).bind(j);
  c.aggressive = aggressive;
  return c;
}

std::string LeftTurnConfig::schema(bool aggressive) {
  return parameters(aggressive).schema(aggressive ? "left_turn_aggressive" : "left_turn_conservative").dump();
}

LeftTurnDemonstrator::LeftTurnDemonstrator(const LeftTurnConfig& config, double step_seconds)
    : DrivingDemonstrator(config.key_interval_steps, step_seconds), config_(config) {}

void LeftTurnDemonstrator::begin_episode(const Scene& scene) {
  DrivingDemonstrator::begin_episode(scene);
  clear_of_path_ = roads_of(scene, "roads_clear_of_path", reader());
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
  const Path& path = path_;
  double s = 0, d = 0;
  locate(scene, path, &s, &d);
  double desired = config_.cruise;

  // Traffic appears anywhere on the main road (random depart positions), so the decision is
  // taken again every step until the ego is committed: creep_distance_m into the junction
  // (creeping, both styles) or 1 m past the stop line (conservative, from its stop).
  const bool creeping = config_.aggressive || phase_ == Phase::edge || edged_;
  const double commit = yield_line_s_ + (creeping ? config_.creep_distance_m - 0.5 : 1.0);
  if (phase_ != Phase::go || s < commit) {
    GoCheck check;
    check.cruise = config_.cruise;
    check.gap_front_s = creeping && !config_.aggressive ? config_.edge_gap_s : config_.gap_s;
    check.gap_back_s = creeping && !config_.aggressive ? config_.edge_gap_behind_s : config_.gap_behind_s;
    check.s_end = merge_s_ + config_.clear_after_m;
    // A main-road vehicle seen braking hard yields to the ego: the aggressive driver counts on
    // it, the conservative one only once it is edging forward.
    check.trust_braking = config_.aggressive || creeping;
    // Traffic the environment says never crosses the ego's path (env_sumo: the minor road
    // beside and behind it, its right turn, the eastbound road beyond the junction). A
    // right-turner predicted straight along its heading would otherwise seem to cut across it.
    check.ignore = [this](const VehicleState& v, double) { return clear_of_path_.contains(v.road); };
    last_conflict_ = predict_conflict(scene, path, s, check);
    const bool clear = !last_conflict_.found;
    // Creeping over the stop line towards creep_distance_m, short of the first main-road lane.
    auto creep = [&] {
      double line = yield_line_s_ + config_.creep_distance_m;
      double near_line = yield_line_s_ - 6.0;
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
      double line = yield_line_s_ - config_.stop_margin_m;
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
