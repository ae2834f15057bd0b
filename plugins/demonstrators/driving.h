// What the scripted drivers share: a KeyboardDriver they press keys on (never writing actions
// directly), a keyed speed tracker, car following along the ego's path, and the conflict
// predictor that decides whether "going now" is safe.
#pragma once

#include <functional>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "geometry.h"
#include "keyboard_driver.h"
#include "priorlab/abi.h"
#include "priorlab/demonstrator.h"

namespace priorlab::demonstrators {

// The plan "go now": from the ego's current state, press up once per key interval until the
// target reaches `cruise` m/s, and drive along the path until the ego's front passes `s_end`
// (or `horizon_s`). Every other vehicle is predicted at constant speed; the plan is unsafe if
// the ego's box (grown by the margins) overlaps another's box grown ahead by speed x gap_front_s
// (it would arrive less than gap_front_s after the ego) or behind by speed x gap_back_s (the
// ego would pass less than gap_back_s behind it).
struct GoCheck {
  double cruise = 10;
  double gap_front_s = 3;
  double gap_back_s = 1;
  double s_end = 0;
  double horizon_s = 12;
  double margin_long = 1.0;           // m added to the ego's length
  double margin_lat = 0.6;            // m added to the ego's width
  const Ring* ring = nullptr;         // predict vehicles on this ring round it (roundabout)
  bool inner_lane_may_change = true;  // ring: inner-lane vehicles count on the outer lane too
  // Predict a vehicle seen braking harder than braking_threshold m/s^2 (it yields to the ego)
  // to keep braking to a stop (the aggressive driver counts on it).
  bool trust_braking = false;
  double braking_threshold = 2.0;
  // Vehicles the driver judges not to come its way (vehicle, its acceleration m/s^2).
  std::function<bool(const VehicleState&, double)> ignore;
};

struct Conflict {
  bool found = false;
  std::string id;
  double time = 0;  // s into the plan
};

// The patience of a driver waiting at a line for a gap: how many steps it has stood there, and
// whether that is longer than it will wait before it accepts a shorter gap.
class Patience {
 public:
  void reset() { standing_steps_ = 0; }
  // Counts the step when the ego stands (under 0.3 m/s) less than `near_m` before the line.
  void observe(double ego_speed, double to_line_m, double near_m) {
    if (ego_speed < 0.3 && to_line_m < near_m) ++standing_steps_;
  }
  bool run_out(double patience_s, double step_seconds) const {
    return standing_steps_ * step_seconds >= patience_s;
  }

 private:
  int standing_steps_ = 0;
};

class DrivingDemonstrator : public Demonstrator {
 public:
  // `key_interval_steps`: at most one speed key every that many steps (human pace);
  // `step_seconds`: the environment's step (EnvSpec::step_seconds, step_seconds_of).
  DrivingDemonstrator(int key_interval_steps, double step_seconds);

  // Reads what the environment publishes for its drivers: the ego's limits, its path, and the
  // path's yield line and merge point.
  void begin_episode(const Scene& scene) override;

 protected:
  // One step's bookkeeping (the driver sees the ego's lane) before the decisions.
  void observe(const Scene& scene);
  // Presses up or down (at most one key, only when the key clock allows) towards the speed
  // level just below `desired` m/s. The level is a multiple of the 2 m/s key step.
  void key_towards(double desired);
  // The highest speed (m/s) that keeps a safe distance to the nearest vehicle ahead on the
  // path within `lane_tolerance` m of lateral offset `d_ego`; +inf when there is none.
  // `ignore(v, along)` (optional) drops vehicles the driver knows will not pull in front of it
  // (along: cosine between the vehicle's heading and the path's).
  double follow_speed(const Scene& scene, const Path& path, double s_front, double d_ego,
                      double lane_tolerance,
                      const std::function<bool(const VehicleState&, double)>& ignore = nullptr) const;
  // Speed (m/s) that brings the ego to a stop `distance` m ahead at a comfortable deceleration.
  static double stopping_speed(double distance, double decel = 2.5);
  Conflict predict_conflict(const Scene& scene, const Path& path, double s_front, const GoCheck& check) const;
  // The ego's front along the path and its lateral offset.
  void locate(const Scene& scene, const Path& path, double* s_front, double* d) const;

  // The name a driver gives in the reasons for what it cannot read from the scene.
  std::string reader() const { return "demonstrator " + style(); }

  KeyboardDriver driver_;
  double dt_;                             // s per environment step
  double max_accel_ = 0, max_decel_ = 0;  // the ego's limits, m/s^2 (the scene's)
  // The ego's path, where on it the ego's road meets the priority road (its stop or entry line)
  // and where it joins the road it merges into (the scene's "ego_path", "yield_line_s",
  // "merge_s").
  Path path_;
  double yield_line_s_ = 0, merge_s_ = 0;
  std::map<std::string, double> last_speed_, accel_;  // the others' speeds and accelerations
};

// The step length of the environment a demonstrator is built for, from its Context; throws
// UserError naming the demonstrator when the host gave no spec.
double step_seconds_of(const Context& context, const char* demonstrator);

}  // namespace priorlab::demonstrators
