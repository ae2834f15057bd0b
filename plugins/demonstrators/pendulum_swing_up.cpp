#include "pendulum_swing_up.h"

#include <algorithm>
#include <cmath>

#include "driving.h"

namespace priorlab::demonstrators {

PendulumSwingUpConfig PendulumSwingUpConfig::from_json(const nlohmann::json& j) {
  PendulumSwingUpConfig c;
  c.g = config_number(j, "g", c.g);
  c.kp = config_number(j, "kp", c.kp);
  c.kd = config_number(j, "kd", c.kd);
  c.balance_angle = config_number(j, "balance_angle", c.balance_angle);
  c.pump_gain = config_number(j, "pump_gain", c.pump_gain);
  c.max_torque = config_number(j, "max_torque", c.max_torque);
  return c;
}

std::string PendulumSwingUpConfig::schema() {
  PendulumSwingUpConfig c;
  auto number = [](double def, double min, double max, const char* text) {
    return nlohmann::json{
        {"type", "number"}, {"minimum", min}, {"maximum", max}, {"default", def}, {"description", text}};
  };
  nlohmann::json schema = {
      {"$schema", "http://json-schema.org/draft-07/schema#"},
      {"title", "pendulum_swing_up"},
      {"type", "object"},
      {"additionalProperties", false},
      {"properties",
       {{"g", number(c.g, 0.1, 100, "m/s^2, the environment's gravity")},
        {"kp", number(c.kp, 0, 100, "N m/rad, balance law")},
        {"kd", number(c.kd, 0, 100, "N m s/rad, balance law")},
        {"balance_angle", number(c.balance_angle, 0, 3.2, "rad from upright where balancing starts")},
        {"pump_gain", number(c.pump_gain, 0, 100, "energy pumping gain (saturated at max_torque)")},
        {"max_torque", number(c.max_torque, 0, 2, "N m, the environment's limit (action = torque / 2)")}}}};
  return schema.dump();
}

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
