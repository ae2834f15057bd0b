// line_world: a point on a line that must reach x = 1 from x = 0 within 40 steps; the action is
// its velocity in [-0.1, 0.1] per step. Observation (x, 1 - x); reward +1 on arrival. The
// smallest complete environment: spec, seeded reset, step with outcome and truncation, scene.
#pragma once

#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/environment.h"

namespace sdk_example {

class LineWorld : public priorlab::Environment {
 public:
  static const char* schema();
  LineWorld(const nlohmann::json& config, const priorlab::Context& context);
  const priorlab::EnvSpec& spec() const override { return spec_; }
  void reset(const priorlab::ResetOptions& options, void* obs) override;
  priorlab::StepResult step(const float* action, void* obs) override;
  const priorlab::Scene& scene() const override { return scene_; }

 private:
  void write(void* obs) const;
  priorlab::EnvSpec spec_;
  priorlab::Scene scene_;
  double x_ = 0, max_speed_ = 0.1, start_noise_ = 0.05;
  int steps_ = 0;
};

}  // namespace sdk_example
