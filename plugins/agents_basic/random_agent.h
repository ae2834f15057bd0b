// The random agent: uniform actions in [-1, 1]^d when exploring, zero when deterministic. It
// never learns; it is the "random" baseline of learning tests and proves the host's loop,
// checkpoints and resume without any learner in the way.
#pragma once

#include <random>

#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/agent.h"

namespace priorlab::basic {

class RandomAgent : public Agent {
 public:
  static const char* schema();
  RandomAgent(const nlohmann::json& config, const Context& context);

  void act(const void* obs, ActMode mode, float* action) override;
  Metrics observe(const Transition& transition) override;
  void save(const std::string& dir) const override;
  void load(const std::string& dir) override;

 private:
  int action_dim_;
  std::mt19937_64 rng_;
  long transitions_ = 0;
};

}  // namespace priorlab::basic
