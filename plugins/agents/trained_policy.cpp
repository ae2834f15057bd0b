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
           "protocol's test policy), which drives");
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

TrainedPolicy::TrainedPolicy(const nlohmann::json& config, const Context& context) {
  const TrainedPolicyConfig c = TrainedPolicyConfig::parameters().bind(config);
  if (!context.env_spec) throw std::runtime_error("trained_policy: no environment spec in the context");
  if (c.run.empty()) throw std::runtime_error("trained_policy: /run: the run folder is required");
  const fs::path config_path = fs::path(c.run) / "config.json";
  std::ifstream in(config_path);
  if (!in)
    throw std::runtime_error(config_path.string() +
                             ": no such file (trained_policy's /run is not a run folder)");
  const nlohmann::json run = nlohmann::json::parse(in);
  const nlohmann::json agent =
      run.value("train", nlohmann::json::object()).value("agent", nlohmann::json::object());
  const std::string agent_name = agent.value("name", std::string());
  const nlohmann::json reg = agent.value("regulariser", nlohmann::json::object());
  // IBRL acts with the better of two proposals by its critics, PPO and GAIL keep other networks:
  // only the actor-critic's own Gaussian policy is what this demonstrator rebuilds.
  if ((agent_name != "actor_critic" && agent_name != "rlpd") ||
      agent.value("imitation_actor", std::string("none")) != "none")
    throw std::runtime_error(
        config_path.string() + ": /train/agent is '" + agent_name +
        "'; trained_policy drives actor_critic and rlpd policies (not ibrl, ppo, gail or bc)");
  // The regularisers' own rule (regularisers.h): entropy squashes unless told not to.
  squashed_ = reg.value("name", std::string("entropy")) == "entropy" && reg.value("squashed", true);
  style_ = run.value("method", agent_name);
  layout_ = nn::layout_of(*context.env_spec);
  action_dim_ = context.env_spec->action_dim;
  policy_ = nn::GaussianPolicy(layout_, action_dim_, squashed_);
  const fs::path dir = fs::path(c.run) / "best" / "agent";
  if (!fs::exists(dir / "policy.pt"))
    throw std::runtime_error((dir / "policy.pt").string() +
                             ": no such file (the run kept no best policy yet)");
  load_policy_file(dir.string(), *policy_, torch::kCPU);
  policy_->eval();
}

bool TrainedPolicy::act(const void* obs, const Scene&, float* action) {
  torch::NoGradGuard no_grad;
  auto dist = policy_->forward(nn::observations_to_tensor(layout_, obs, 1));
  auto out = (squashed_ ? torch::tanh(dist.mean) : dist.mean).contiguous();
  std::copy(out.data_ptr<float>(), out.data_ptr<float>() + action_dim_, action);
  return true;
}

}  // namespace priorlab::agents
