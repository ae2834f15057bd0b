// pendulum_swing_up: a continuous scripted expert for env_classic's pendulum (Gymnasium's
// Pendulum-v1): energy pumping far from the top, a PD (pole placement on the linearised
// model) balance near it. Not a keyboard driver: the pendulum is not driving.
//
// Model (env_classic/pendulum.h): theta_ddot = a sin(theta) + b u, a = 3 g / (2 l), b = 3 / (m l^2),
// theta = 0 upright, u = 2 x action N m in [-2, 2]. With E = theta_dot^2 / 2 + a cos(theta),
// dE/dt = b u theta_dot and the upright rest has E* = a: pumping applies full torque in the
// direction of theta_dot while E < E* (and against it while above), and the balance law
// u = -(kp theta + kd theta_dot) takes over once |theta| < balance_angle and the energy is
// close to E*. The observation gives theta = atan2(sin, cos) and theta_dot directly.
#pragma once

#include <nlohmann/json.hpp>

#include "priorlab/parameters.h"

#include "priorlab/demonstrator.h"

namespace priorlab::demonstrators {

// The swing-up's settings: the rows of PendulumSwingUpConfig::parameters give each its default,
// range and meaning.
struct PendulumSwingUpConfig {
  double g;              // m/s^2, as the environment's
  double kp, kd;         // N m per rad, N m s per rad
  double balance_angle;  // rad from the top where the balance law takes over
  double pump_gain;      // N m per (J-like energy unit x rad/s), saturated at max torque
  double max_torque;     // N m

  static const Parameters<PendulumSwingUpConfig>& parameters();
  static PendulumSwingUpConfig from_json(const nlohmann::json& config);
  static std::string schema();
};

class PendulumSwingUp final : public Demonstrator {
 public:
  explicit PendulumSwingUp(const PendulumSwingUpConfig& config) : config_(config) {}
  std::string style() const override { return "swing_up"; }
  void begin_episode(const Scene&) override {}
  bool act(const void* obs, const Scene& scene, float* action) override;

 private:
  PendulumSwingUpConfig config_;
};

}  // namespace priorlab::demonstrators
