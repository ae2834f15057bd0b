// trained_policy: a demonstrator that drives with a trained actor-critic's policy, as the test
// episodes do (its deterministic action: the mean, through tanh when squashed). It makes a run's
// own driving a demonstration file (`priorlab demos collect --demonstrator trained_policy
// --demonstrator-config '{"run": RUN}' --keep-all --split test`): the states a policy visits, for
// prior_probe's --states (docs/priors.md: where a policy departs from its prior along its own
// episodes), or as demonstrations for a prior of its own.
#pragma once

#include <string>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/demonstrator.h"
#include "priorlab/parameters.h"
#include "priorlab/torch/networks.h"

namespace priorlab::agents {

// What a finished run's config.json says of the policy it trained: what trained_policy and
// prior_probe --policy both read before they rebuild it.
struct RunSettings {
  std::string config_path;  // RUN/config.json, for the callers' one-line refusals
  nlohmann::json config;    // the whole file
  std::string agent;        // /train/agent/name
  nlohmann::json regulariser;
  bool imitation = false;  // IBRL's imitation actor: it acts with its critics too
  bool squashed = false;   // the regularisers' own rule (regularisers.h): entropy squashes unless told not to
};
RunSettings read_run_settings(const std::string& run);

// The run's best policy (RUN/best/agent/policy.pt, the paper protocol's test policy) in the
// Gaussian policy network its settings describe, on the CPU, in eval mode. RUN may also be a
// ledger record made with `priorlab ledger add --with-policy` (its config.json beside policy/,
// the same files): a run whose folder is gone is driven again from the ledger on any machine.
nn::GaussianPolicy load_best_policy(const std::string& run, const nn::ObsLayout& layout, int action_dim,
                                    bool squashed);

struct TrainedPolicyConfig {
  std::string run;
  static const Parameters<TrainedPolicyConfig>& parameters();
};

class TrainedPolicy : public Demonstrator {
 public:
  static std::string schema();
  TrainedPolicy(const nlohmann::json& config, const Context& context);

  std::string style() const override { return style_; }
  void begin_episode(const Scene&) override {}
  bool act(const void* obs, const Scene& scene, float* action) override;

 private:
  nn::ObsLayout layout_;
  int action_dim_;
  bool squashed_ = false;
  std::string style_;
  nn::GaussianPolicy policy_{nullptr};
};

}  // namespace priorlab::agents
