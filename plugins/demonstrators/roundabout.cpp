#include "roundabout.h"

#include <algorithm>
#include <cmath>

namespace priorlab::demonstrators {

namespace {

Parameters<RoundaboutConfig> roundabout_parameters() {
  using C = RoundaboutConfig;
  Parameters<C> p("roundabout");
  p.number("entry_gap_s", &C::entry_gap_s, 1.5, Range::between(0, 10),
           "s a ring vehicle may at least arrive after the ego has merged");
  p.number("gap_behind_s", &C::gap_behind_s, 0.5, Range::between(0, 10),
           "s the ego enters at least behind a ring vehicle that passed");
  p.number("merge_clear_m", &C::merge_clear_m, 8.0, Range::between(0, 60),
           "m into the ring the entry check covers");
  p.number("approach_speed", &C::approach_speed, 6.0, Range::between(2, 10),
           "m/s towards the entry while it is not clear");
  p.number("entry_speed", &C::entry_speed, 8.0, Range::between(2, 10),
           "m/s at most until the ego is on the ring");
  p.number("exit_guess_speed", &C::exit_guess_speed, 9.0, Range::between(0, 30),
           "m/s: a slower, not accelerating outer-ring vehicle near the east exit is taken to turn off");
  p.number("exit_guess_m", &C::exit_guess_m, 30.0, Range::between(0, 100),
           "m before the east exit where that guess is made");
  p.number("cruise_speed", &C::cruise, 10.0, Range::between(2, 10), "m/s on the ring and after");
  p.number("lane_gap_m", &C::lane_gap_m, 6.0, Range::between(0, 50),
           "m of free lane needed ahead and behind for a lane change");
  p.number("lane_gap_s", &C::lane_gap_s, 2.5, Range::between(0, 10), "s x closing speed added to lane_gap_m");
  p.number("exit_prepare_m", &C::exit_prepare_m, 140.0, Range::between(10, 200),
           "m before the exit where the ego asks for the outer lane");
  p.number("entry_patience_s", &C::entry_patience_s, 3.0, Range::between(0, 60),
           "s standing at the entry line without a gap before it accepts entry_edge_gap_s (0: at once)");
  p.number("entry_edge_gap_s", &C::entry_edge_gap_s, 0.8, Range::between(0, 10),
           "entry gap once its patience ran out; braking ring vehicles count as yielding");
  p.number("exit_slow_m", &C::exit_slow_m, 30.0, Range::between(0, 100),
           "m before the exit where it slows down if still inside");
  p.number("exit_slow_speed", &C::exit_slow_speed, 6.0, Range::between(2, 10), "m/s it slows to there");
  p.number("inner_exit_gap_s", &C::inner_exit_gap_s, 1.5, Range::between(0, 10),
           "s an outer-lane vehicle must reach the exit before or after an ego leaving from the inner lane");
  p.number(
      "exit_patience_s", &C::exit_patience_s, 3.0, Range::between(0, 60),
      "s standing before the inner-lane exit without a gap before it accepts exit_edge_gap_s (0: at once)");
  p.number(
      "exit_edge_gap_s", &C::exit_edge_gap_s, 0.8, Range::between(0, 10),
      "inner-lane exit gap once its patience ran out; then only a vehicle within 3 m of the crossing stops "
      "it");
  p.boolean("use_inner_lane", &C::use_inner_lane, true, "move to the inner lane on the ring");
  p.integer("key_interval_steps", &C::key_interval_steps, 3, Range::between(1, 20),
            "at most one speed key per this many environment steps (0.1 s in env_sumo; human pace)");
  return p;
}

}  // namespace

const Parameters<RoundaboutConfig>& RoundaboutConfig::parameters() {
  static const Parameters<RoundaboutConfig> table = roundabout_parameters();
  return table;
}

RoundaboutConfig RoundaboutConfig::from_json(const nlohmann::json& j) { return parameters().bind(j); }

std::string RoundaboutConfig::schema() { return parameters().schema("roundabout").dump(); }

RoundaboutDemonstrator::RoundaboutDemonstrator(const RoundaboutConfig& config, double step_seconds)
    : DrivingDemonstrator(config.key_interval_steps, step_seconds), config_(config) {}

void RoundaboutDemonstrator::begin_episode(const Scene& scene) {
  DrivingDemonstrator::begin_episode(scene);
  ring_ = Ring::of(scene, reader());
  ring_exit_s_ = scene.fact("ring_exit_s", reader());
  phase_ = Phase::approach;
  entry_patience_.reset();
  exit_patience_.reset();
}

std::string RoundaboutDemonstrator::debug() const {
  std::string out = phase_ == Phase::approach ? "approach" : (phase_ == Phase::ring ? "ring" : "exit");
  if (last_conflict_.found)
    out +=
        " conflict " + last_conflict_.id + " at +" + std::to_string(last_conflict_.time).substr(0, 4) + " s";
  return out;
}

bool RoundaboutDemonstrator::lane_gap_ok(const Scene& scene, const Path& path, double s_front,
                                         double target_d) const {
  const double v_ego = scene.ego.speed, s_rear = s_front - scene.ego.length;
  for (const VehicleState& v : scene.others) {
    // Traffic entering from an arm joins the outer lane: none may be close by. One standing at
    // its entry line waits for the ring (the reference's short arms hold a queue at every
    // entry, which would otherwise forbid the change for good).
    const bool entering = ring_.is_entering(v) && v.speed > 1.0;
    if (target_d < 0.5 * ring_.lane_width && entering &&
        std::hypot(v.x - scene.ego.x, v.y - scene.ego.y) < config_.lane_gap_m + 20.0)
      return false;
    double s = 0, d = 0;
    path.project({v.x, v.y}, &s, &d);
    if (std::fabs(d - target_d) > 1.8) continue;
    double half = 0.5 * v.length;
    if (s >= s_front - 0.5 * scene.ego.length) {
      double gap = s - half - s_front;
      if (gap < config_.lane_gap_m + std::max(0.0, v_ego - v.speed) * config_.lane_gap_s) return false;
    } else {
      double gap = s_rear - (s + half);
      if (gap < config_.lane_gap_m + std::max(0.0, v.speed - v_ego) * config_.lane_gap_s + 0.5 * v.speed)
        return false;
    }
  }
  return true;
}

bool RoundaboutDemonstrator::inner_exit_clear(const Scene& scene, const Path& path, double s,
                                              bool impatient) const {
  // Impatient (standing there for exit_patience_s), it takes the shorter exit_edge_gap_s and
  // only a vehicle within 3 m of the crossing, not 6 m, stops it.
  const double gap_s = impatient ? config_.exit_edge_gap_s : config_.inner_exit_gap_s;
  const double crossing_m = impatient ? 3.0 : 6.0;
  const double t_ego = std::max(0.0, ring_exit_s_ - s) / std::max(scene.ego.speed, 1.0);
  for (const VehicleState& v : scene.others) {
    // Traffic on an arm or entering from it yields to the ring (the ego included).
    if (ring_.on_arm(v)) continue;
    double sv = 0, dv = 0;
    path.project({v.x, v.y}, &sv, &dv);
    if (std::fabs(dv) > 0.5 * ring_.lane_width) continue;  // not on the outer lane
    const double to_exit = ring_exit_s_ - sv;
    if (to_exit < -4.0 || to_exit > 60.0) continue;  // past the crossing, or far
    if (to_exit < crossing_m) return false;          // in or at the crossing
    if (v.speed < 0.5) continue;                     // queued before it: the ego crosses in front
    if (std::fabs(to_exit / v.speed - t_ego) < gap_s) return false;
  }
  return true;
}

bool RoundaboutDemonstrator::act(const void*, const Scene& scene, float* action) {
  observe(scene);
  const Path& path = path_;
  double s = 0, d = 0;
  locate(scene, path, &s, &d);
  double desired = config_.cruise;
  const bool inner = d > 0.5 * ring_.lane_width;
  const double lane_d = inner ? ring_.lane_width : 0.0;

  if (phase_ == Phase::approach) {
    if (s > yield_line_s_ + 1.0) {
      phase_ = Phase::ring;
    } else {
      GoCheck check;
      check.cruise = config_.cruise;
      // Standing at the line: after entry_patience_s it accepts a shorter gap and counts on
      // ring traffic that brakes for it.
      entry_patience_.observe(scene.ego.speed, yield_line_s_ - s, 3.0);
      const bool impatient = entry_patience_.run_out(config_.entry_patience_s, dt_);
      check.gap_front_s = impatient ? config_.entry_edge_gap_s : config_.entry_gap_s;
      check.trust_braking = impatient;
      check.gap_back_s = config_.gap_behind_s;
      check.s_end = merge_s_ + config_.merge_clear_m;
      check.ring = &ring_;
      // Outer-lane traffic about to leave by the exit before the ego's entry has slowed down
      // for the turn (through traffic runs at 15-28 m/s there); a driver reads that as "it is
      // turning off".
      const double guess_speed = config_.exit_guess_speed, guess_m = config_.exit_guess_m;
      check.ignore = [this, guess_speed, guess_m](const VehicleState& v, double accel) {
        if (!ring_.on_ring(v) || ring_.on_inner_lane(v)) return false;
        double to_exit = (ring_.previous_exit_angle - ring_.angle_of(v)) * ring_.outer_radius;
        return to_exit > 0 && to_exit < guess_m && v.speed < guess_speed && accel < 0.3;
      };
      last_conflict_ = predict_conflict(scene, path, s, check);
      if (last_conflict_.found)
        desired = std::min(config_.approach_speed, stopping_speed(yield_line_s_ - 0.5 - s, 2.0));
      else
        desired = std::min(desired, config_.entry_speed);
    }
  }
  if (phase_ == Phase::ring && s > ring_exit_s_ + 2.0) phase_ = Phase::exit;
  if (phase_ == Phase::ring) {
    const double to_exit = ring_exit_s_ - s;
    if (!inner && config_.use_inner_lane && s > merge_s_ + 8.0 && to_exit > config_.exit_prepare_m + 10.0) {
      // Press while the gap is there; let go when it closes before the change has begun.
      bool ok = lane_gap_ok(scene, path, s, ring_.lane_width);
      if (driver_.lane_request() == 0 && ok) driver_.press(Key::left);
      if (driver_.lane_request() != 0 && !ok) driver_.release_lane();
    } else if (inner && to_exit < config_.exit_prepare_m) {
      bool ok = lane_gap_ok(scene, path, s, 0.0);
      if (driver_.lane_request() == 0 && ok) driver_.press(Key::right);
      if (driver_.lane_request() != 0 && !ok) driver_.release_lane();
      if (to_exit < config_.exit_slow_m) {
        desired = std::min(desired, config_.exit_slow_speed);
        // Still inside near the exit: leave from the inner lane when the outer lane is clear
        // at the crossing, else stop short of it.
        exit_patience_.observe(scene.ego.speed, to_exit, 8.0);
        const bool impatient = exit_patience_.run_out(config_.exit_patience_s, dt_);
        if (!inner_exit_clear(scene, path, s, impatient))
          desired = std::min(desired, stopping_speed(to_exit - 3.0, 2.0));
      }
    } else if (driver_.lane_request() > 0 && (inner || to_exit < config_.exit_prepare_m + 10.0)) {
      driver_.release_lane();
    }
  }
  // A vehicle waiting on an entry lane (still at an angle to the ring) yields to the ring
  // traffic: following it would stop the ego on the ring and both would wait for ever.
  auto yielding = [this](const VehicleState& v, double along) { return ring_.is_entering(v) && along < 0.8; };
  desired = std::min(desired, follow_speed(scene, path, s, lane_d, 1.8, yielding));
  key_towards(desired);
  driver_.action(action);
  return true;
}

}  // namespace priorlab::demonstrators
