// bc: the paper's behavioural-cloning baseline (Sec. V-D, Table 2; docs/reference/paper.md, Expert
// prior: the ensemble prior used as the policy, acting with the mixture mean at test time). The
// policy is the prior fitted in the manifest's prior stage, handed over by the host as
// Context::prior: nothing is learnt during RL training (observe() returns no metrics) and a
// checkpoint holds only a marker (and the sampling RNG).
//
// act(): deterministic -> the prior's mean clipped to [-1, 1]. explore -> the same mean by
// default (config explore "mean"); with explore "sample", a draw from N(mean, std^2), clipped.
#pragma once

#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/agent.h"
#include "priorlab/parameters.h"
#include "priorlab/prior.h"

namespace priorlab::priors {

// BC's one setting; BcConfig::parameters (bc_agent.cpp) gives its default and meaning.
struct BcConfig {
  std::string explore;  // "mean" or "sample"
  static const Parameters<BcConfig>& parameters();
};

class BcAgent : public Agent {
 public:
  static std::string schema();
  BcAgent(const nlohmann::json& config, const Context& context);

  void act(const void* obs, ActMode mode, float* action) override;
  Metrics observe(const Transition& transition) override;
  void save(const std::string& dir) const override;
  void load(const std::string& dir) override;

 private:
  std::shared_ptr<Prior> prior_;
  int action_dim_;
  bool sample_when_exploring_;
  std::vector<float> mean_, std_;
  std::mt19937_64 rng_;
  std::normal_distribution<float> normal_{0.0f, 1.0f};
};

}  // namespace priorlab::priors
