// Pendulum: Gymnasium's Pendulum-v1 (dynamics, reward, 200-step episodes), a cheap continuous
// control task for checking that the host and the agents learn at all.
//
// State (theta, theta_dot), theta = 0 upright. Observation (cos theta, sin theta, theta_dot),
// float32. Action a in [-1, 1] is the torque u = 2a N m. Per step (dt = 0.05 s):
//   reward = -(normalise(theta)^2 + 0.1 theta_dot^2 + 0.001 u^2)        (before the update)
//   theta_dot' = clip(theta_dot + (3 g / (2 l) sin theta + 3 / (m l^2) u) dt, -8, 8)
//   theta' = theta + theta_dot' dt
// Reset draws theta ~ U(-pi, pi), theta_dot ~ U(-1, 1). The time cap is a truncation.
#pragma once

#include <random>

#include <nlohmann/json.hpp>

#include "priorlab/environment.h"
#include "priorlab/parameters.h"

namespace priorlab::classic {

// The pendulum's settings: the rows of PendulumConfig::parameters (pendulum.cpp).
struct PendulumConfig {
  double g;
  int max_episode_steps;
  static const Parameters<PendulumConfig>& parameters();
};

class Pendulum : public Environment {
 public:
  static std::string schema();
  explicit Pendulum(const nlohmann::json& config);
  explicit Pendulum(const PendulumConfig& config);

  const EnvSpec& spec() const override { return spec_; }
  void reset(const ResetOptions& options, void* obs) override;
  StepResult step(const float* action, void* obs) override;
  const Scene& scene() const override { return scene_; }

  // For tests: put the pendulum in a given state.
  void set_state(double theta, double theta_dot, void* obs);

 private:
  void write_obs(void* obs) const;

  EnvSpec spec_;
  double g_, m_ = 1.0, l_ = 1.0, dt_ = 0.05, max_speed_ = 8.0, max_torque_ = 2.0;
  double theta_ = 0, theta_dot_ = 0;
  int steps_ = 0;
  Scene scene_;
  std::mt19937_64 rng_;
};

}  // namespace priorlab::classic
