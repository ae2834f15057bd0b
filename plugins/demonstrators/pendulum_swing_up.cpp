#include "pendulum_swing_up.h"

#include <algorithm>
#include <cmath>

#include "driving.h"

namespace priorlab::demonstrators {

const Parameters<PendulumSwingUpConfig>& PendulumSwingUpConfig::parameters() {
  using C = PendulumSwingUpConfig;
  static const Parameters<C> table = [] {
    Parameters<C> p("pendulum_swing_up");
    p.number("g", &C::g, 10.0, Range::between(0.1, 100), "m/s^2, the environment's gravity");
    p.number("kp", &C::kp, 10.0, Range::between(0, 100), "N m/rad, balance law");
    p.number("kd", &C::kd, 2.0, Range::between(0, 100), "N m s/rad, balance law");
    p.number("balance_angle", &C::balance_angle, 0.6, Range::between(0, 3.2),
             "rad from upright where balancing starts");
    p.number("pump_gain", &C::pump_gain, 1.0, Range::between(0, 100),
             "energy pumping gain (saturated at max_torque)");
    p.number("max_torque", &C::max_torque, 2.0, Range::between(0, 2),
             "N m, the environment's limit (action = torque / 2)");
    return p;
  }();
  return table;
}

PendulumSwingUpConfig PendulumSwingUpConfig::from_json(const nlohmann::json& j) {
  return parameters().bind(j);
}

std::string PendulumSwingUpConfig::schema() { return parameters().schema("pendulum_swing_up").dump(); }

bool PendulumSwingUp::act(const void* obs, const Scene&, float* action) {
  const float* o = static_cast<const float*>(obs);
  const double theta = std::atan2(o[1], o[0]), theta_dot = o[2];
  const double a = 1.5 * config_.g, b = 3.0;  // m = l = 1 (Gymnasium)
  const double energy = 0.5 * theta_dot * theta_dot + a * std::cos(theta);
  const double target = a;
  double u;
  if (std::fabs(theta) < config_.balance_angle && std::fabs(energy - target) < 0.5 * a) {
    u = -(config_.kp * theta + config_.kd * theta_dot);
  } else {
    u = config_.pump_gain * (target - energy) * theta_dot / b;
    // A pendulum hanging at rest has theta_dot = 0: kick it.
    if (std::fabs(theta_dot) < 1e-3 && energy < target) u = config_.max_torque;
  }
  u = std::clamp(u, -config_.max_torque, config_.max_torque);
  action[0] = static_cast<float>(u / 2.0);
  return true;
}

}  // namespace priorlab::demonstrators
