#include "pendulum.h"

#include <algorithm>
#include <cmath>

namespace priorlab::classic {

namespace {
constexpr double kPi = 3.14159265358979323846;
double normalise_angle(double x) { return std::fmod(std::fmod(x + kPi, 2 * kPi) + 2 * kPi, 2 * kPi) - kPi; }
}  // namespace

const Parameters<PendulumConfig>& PendulumConfig::parameters() {
  static const Parameters<PendulumConfig> table = [] {
    Parameters<PendulumConfig> p("pendulum");
    p.number("g", &PendulumConfig::g, 10.0, Range::above(0), "Gravity (m/s^2); Gymnasium's default is 10.");
    p.integer("max_episode_steps", &PendulumConfig::max_episode_steps, 200, Range::at_least(1),
              "Time cap (a truncation).");
    return p;
  }();
  return table;
}

std::string Pendulum::schema() { return PendulumConfig::parameters().schema("pendulum").dump(); }

Pendulum::Pendulum(const nlohmann::json& config) : Pendulum(PendulumConfig::parameters().bind(config)) {}

Pendulum::Pendulum(const PendulumConfig& config) : g_(config.g) {
  spec_.name = "pendulum";
  spec_.obs_shape = {3};
  spec_.obs_dtype = DType::float32;
  spec_.action_dim = 1;
  spec_.action_low = {-static_cast<float>(max_torque_)};
  spec_.action_high = {static_cast<float>(max_torque_)};
  spec_.action_names = {"torque_Nm"};
  spec_.max_episode_steps = config.max_episode_steps;
  spec_.step_seconds = dt_;
}

void Pendulum::write_obs(void* obs) const {
  float* o = static_cast<float*>(obs);
  o[0] = static_cast<float>(std::cos(theta_));
  o[1] = static_cast<float>(std::sin(theta_));
  o[2] = static_cast<float>(theta_dot_);
}

void Pendulum::set_state(double theta, double theta_dot, void* obs) {
  theta_ = theta;
  theta_dot_ = theta_dot;
  steps_ = 0;
  scene_ = Scene();
  scene_.state = {theta_, theta_dot_};
  write_obs(obs);
}

void Pendulum::reset(const ResetOptions& options, void* obs) {
  rng_.seed(options.seed);
  std::uniform_real_distribution<double> angle(-kPi, kPi), speed(-1.0, 1.0);
  double theta = angle(rng_);
  double theta_dot = speed(rng_);
  set_state(theta, theta_dot, obs);
}

StepResult Pendulum::step(const float* action, void* obs) {
  double u = std::clamp(static_cast<double>(action[0]), -1.0, 1.0) * max_torque_;
  double th = normalise_angle(theta_);
  double cost = th * th + 0.1 * theta_dot_ * theta_dot_ + 0.001 * u * u;
  double new_theta_dot =
      theta_dot_ + (3.0 * g_ / (2.0 * l_) * std::sin(theta_) + 3.0 / (m_ * l_ * l_) * u) * dt_;
  new_theta_dot = std::clamp(new_theta_dot, -max_speed_, max_speed_);
  theta_ = theta_ + new_theta_dot * dt_;
  theta_dot_ = new_theta_dot;
  ++steps_;
  write_obs(obs);
  scene_.time = steps_ * dt_;
  scene_.state = {theta_, theta_dot_};
  StepResult r;
  r.reward = -cost;
  if (steps_ >= spec_.max_episode_steps) {
    r.truncated = true;
    r.outcome = Outcome::timeout;
  }
  return r;
}

}  // namespace priorlab::classic
