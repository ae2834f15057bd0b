// KeyboardDriver: the paper's keyboard interface for collecting driving demonstrations
// (Sec. V-B; docs/reference/paper.md, Demonstrations), as a state machine that both a person
// (the `keyboard` demonstrator) and the scripted drivers press keys on, so that every driving
// demonstration has the same discrete, human character.
//
//   up / down    target speed +/- 2 m/s, clamped to [0, 10] m/s; 2 m/s at the episode start
//   left / right request a lane change and hold it until the ego's lane index changes
//                (or the request is released or replaced by the other direction)
//   no key       keep the last target speed and the held lane request
//
// The action it writes is env_sumo's: a0 = target / 5 - 1 (target speed (a0 + 1) * 5 m/s);
// a1 = -1 for left (env_sumo: a1 < -1/3 -> higher lane index), +1 for right, 0 for none.
//
// Human pace: a longitudinal key is accepted at most once every `min_press_interval_steps`
// steps (1: every step); a refused press changes nothing and press() returns false.
#pragma once

namespace priorlab::demonstrators {

enum class Key { none, up, down, left, right };
const char* to_string(Key key);

class KeyboardDriver {
 public:
  struct Config {
    double speed_step = 2.0;     // m/s per up/down press
    double max_speed = 10.0;     // m/s
    double initial_speed = 2.0;  // m/s, target at the episode start
    int min_press_interval_steps = 1;
  };

  KeyboardDriver() : KeyboardDriver(Config()) {}
  explicit KeyboardDriver(const Config& config);

  // A new episode: target back to the initial speed, no lane request, key clock cleared.
  void reset(int lane_index);
  // Presses a key at this step. Returns false when a longitudinal key was refused (pressed
  // sooner than min_press_interval_steps after the previous accepted one) or for Key::none.
  bool press(Key key);
  // Lets go of a held lane-change key.
  void release_lane();
  // Called once per step with the ego's current lane index, before any press: counts the step
  // and ends a held lane request once the lane index differs from the one it was pressed on.
  void observe(int lane_index);
  // The action for this step (2 values in [-1, 1]).
  void action(float* out) const;

  double target_speed() const { return target_; }
  // +1: left (towards higher lane indices), -1: right, 0: none.
  int lane_request() const { return lane_request_; }
  bool can_press_longitudinal() const;
  const Config& config() const { return config_; }

 private:
  Config config_;
  double target_ = 2.0;
  int lane_request_ = 0;
  int lane_at_request_ = -1;
  int lane_ = -1;
  long step_ = 0;
  long last_press_step_ = -1000000;
};

}  // namespace priorlab::demonstrators
