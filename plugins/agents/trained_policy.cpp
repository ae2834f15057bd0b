#include "trained_policy.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common.h"
#include "priorlab/torch/observations.h"

namespace priorlab::agents {

namespace fs = std::filesystem;

const Parameters<TrainedPolicyConfig>& TrainedPolicyConfig::parameters() {
  static const Parameters<TrainedPolicyConfig> table = [] {
    using C = TrainedPolicyConfig;
    Parameters<C> p("trained_policy");
    p.text("run", &C::run, "",
           "Run folder of an actor_critic or rlpd run: its config.json, and best/agent/policy.pt (the paper "
           "protocol's test policy), which drives; or its ledger record made with --with-policy "
           "(policy/policy.pt)");
    return p;
  }();
  return table;
}

std::string TrainedPolicy::schema() {
  return TrainedPolicyConfig::parameters()
      .schema("trained_policy",
              "Drives with a trained actor-critic's policy as its test episodes do (the mean action, "
              "tanh-squashed for SAC): a run's own states as a demonstration file")
      .dump();
}

RunSettings read_run_settings(const std::string& run) {
  RunSettings r;
  r.config_path = (fs::path(run) / "config.json").string();
  std::ifstream in(r.config_path);
  if (!in) throw std::runtime_error(r.config_path + ": no such file (not a run folder)");
  r.config = nlohmann::json::parse(in);
  const nlohmann::json agent =
      r.config.value("train", nlohmann::json::object()).value("agent", nlohmann::json::object());
  r.agent = agent.value("name", std::string());
  r.regulariser = agent.value("regulariser", nlohmann::json::object());
  r.imitation = agent.value("imitation_actor", std::string("none")) != "none";
  r.squashed = r.regulariser.value("name", std::string("entropy")) == "entropy" &&
               r.regulariser.value("squashed", true);
  return r;
}

nn::GaussianPolicy load_best_policy(const std::string& run, const nn::ObsLayout& layout, int action_dim,
                                    bool squashed) {
  fs::path dir = fs::path(run) / "best" / "agent";
  const fs::path record = fs::path(run) / "policy";  // a ledger record's copy of best/agent
  if (!fs::exists(dir / "policy.pt") && fs::exists(record / "policy.pt")) dir = record;
  if (!fs::exists(dir / "policy.pt"))
    throw std::runtime_error((dir / "policy.pt").string() +
                             ": no such file (the run kept no best policy yet; a ledger record keeps "
                             "it as policy/ only when recorded with --with-policy)");
  nn::GaussianPolicy policy(layout, action_dim, squashed);
  load_policy_file(dir.string(), *policy, torch::kCPU);
  policy->eval();
  return policy;
}

TrainedPolicy::TrainedPolicy(const nlohmann::json& config, const Context& context) {
  const TrainedPolicyConfig c = TrainedPolicyConfig::parameters().bind(config);
  if (!context.env_spec) throw std::runtime_error("trained_policy: no environment spec in the context");
  if (c.run.empty()) throw std::runtime_error("trained_policy: /run: the run folder is required");
  const RunSettings run = read_run_settings(c.run);
  // IBRL acts with the better of two proposals by its critics, PPO and GAIL keep other networks:
  // only the actor-critic's own Gaussian policy is what this demonstrator rebuilds.
  if ((run.agent != "actor_critic" && run.agent != "rlpd") || run.imitation)
    throw std::runtime_error(
        run.config_path + ": /train/agent is '" + run.agent +
        "'; trained_policy drives actor_critic and rlpd policies (not ibrl, ppo, gail or bc)");
  squashed_ = run.squashed;
  style_ = run.config.value("method", run.agent);
  layout_ = nn::layout_of(*context.env_spec);
  action_dim_ = context.env_spec->action_dim;
  policy_ = load_best_policy(c.run, layout_, action_dim_, squashed_);
}

bool TrainedPolicy::act(const void* obs, const Scene&, float* action) {
  torch::NoGradGuard no_grad;
  auto dist = policy_->forward(nn::observations_to_tensor(layout_, obs, 1));
  auto out = (squashed_ ? torch::tanh(dist.mean) : dist.mean).contiguous();
  std::copy(out.data_ptr<float>(), out.data_ptr<float>() + action_dim_, action);
  return true;
}

}  // namespace priorlab::agents
