#include "line_world.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace sdk_example {

const char* LineWorld::schema() {
  return R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "type": "object", "additionalProperties": false,
  "properties": {
    "max_speed": {"type": "number", "exclusiveMinimum": 0, "default": 0.1, "description": "Largest step length"},
    "start_noise": {"type": "number", "minimum": 0, "default": 0.05, "description": "Uniform noise on the start position"}
  }
})json";
}

LineWorld::LineWorld(const nlohmann::json& config, const priorlab::Context&) {
  // The host has validated the config and filled in the schema's defaults.
  max_speed_ = config.at("max_speed").get<double>();
  spec_.name = "line_world";
  spec_.obs_shape = {2};
  spec_.obs_dtype = priorlab::DType::float32;
  spec_.action_dim = 1;
  spec_.action_low = {static_cast<float>(-max_speed_)};
  spec_.action_high = {static_cast<float>(max_speed_)};
  spec_.action_names = {"velocity"};
  spec_.max_episode_steps = 40;
  spec_.step_seconds = 0.1;
  start_noise_ = config.at("start_noise").get<double>();
}

void LineWorld::reset(const priorlab::ResetOptions& options, void* obs) {
  std::mt19937_64 rng(options.seed);
  x_ = std::uniform_real_distribution<double>(-start_noise_, start_noise_)(rng);
  steps_ = 0;
  scene_ = priorlab::Scene{};
  scene_.state = {x_};
  write(obs);
}

priorlab::StepResult LineWorld::step(const float* action, void* obs) {
  priorlab::StepResult r;
  const double a = std::clamp(static_cast<double>(action[0]), -1.0, 1.0);
  x_ += a * max_speed_;  // [-1, 1] -> [-max_speed, max_speed], the spec's affine map
  ++steps_;
  scene_.time = steps_ * spec_.step_seconds;
  scene_.state = {x_};
  if (x_ >= 1.0) {
    r.reward = 1.0;
    r.terminated = true;
    r.outcome = priorlab::Outcome::success;
  } else if (steps_ >= spec_.max_episode_steps) {
    r.truncated = true;
    r.outcome = priorlab::Outcome::timeout;
  }
  r.dynamics.valid = true;
  r.dynamics.speed = a * max_speed_ / spec_.step_seconds;
  write(obs);
  return r;
}

void LineWorld::write(void* obs) const {
  float* o = static_cast<float*>(obs);
  o[0] = static_cast<float>(x_);
  o[1] = static_cast<float>(1.0 - x_);
}

}  // namespace sdk_example
