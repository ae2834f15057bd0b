#include "keyboard_driver.h"

#include <algorithm>

namespace priorlab::demonstrators {

const char* to_string(Key key) {
  switch (key) {
    case Key::none:
      return "none";
    case Key::up:
      return "up";
    case Key::down:
      return "down";
    case Key::left:
      return "left";
    case Key::right:
      return "right";
  }
  return "unknown";
}

KeyboardDriver::KeyboardDriver(const Config& config) : config_(config) {
  config_.min_press_interval_steps = std::max(1, config_.min_press_interval_steps);
  reset(-1);
}

void KeyboardDriver::reset(int lane_index) {
  target_ = std::clamp(config_.initial_speed, 0.0, config_.max_speed);
  lane_request_ = 0;
  lane_at_request_ = -1;
  lane_ = lane_index;
  step_ = 0;
  last_press_step_ = -1000000;
}

bool KeyboardDriver::can_press_longitudinal() const {
  return step_ - last_press_step_ >= config_.min_press_interval_steps;
}

bool KeyboardDriver::press(Key key) {
  switch (key) {
    case Key::none:
      return false;
    case Key::up:
    case Key::down: {
      if (!can_press_longitudinal()) return false;
      double delta = key == Key::up ? config_.speed_step : -config_.speed_step;
      target_ = std::clamp(target_ + delta, 0.0, config_.max_speed);
      last_press_step_ = step_;
      return true;
    }
    case Key::left:
    case Key::right:
      lane_request_ = key == Key::left ? +1 : -1;
      lane_at_request_ = lane_;
      return true;
  }
  return false;
}

void KeyboardDriver::release_lane() {
  lane_request_ = 0;
  lane_at_request_ = -1;
}

void KeyboardDriver::observe(int lane_index) {
  ++step_;
  lane_ = lane_index;
  if (lane_request_ != 0 && lane_index >= 0 && lane_at_request_ >= 0 && lane_index != lane_at_request_)
    release_lane();
}

void KeyboardDriver::action(float* out) const {
  out[0] = static_cast<float>(std::clamp(target_ / 5.0 - 1.0, -1.0, 1.0));
  out[1] = lane_request_ > 0 ? -1.0f : (lane_request_ < 0 ? 1.0f : 0.0f);
}

}  // namespace priorlab::demonstrators
