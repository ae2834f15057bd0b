// gail: generative adversarial imitation (the paper's GAIL baseline). The generator is the ppo
// agent itself (composition: this class owns a Ppo and hooks into its rollouts); the
// discriminator D(s, a) has the Q network's shape with a sigmoid output. Per PPO update:
//   rewards    r_t = log(D(s_t, a_t) + 1e-8)                       (before GAE)
//              or, with "reward": "minus_log_one_minus_d", r_t = -log(1 - D(s_t, a_t) + 1e-8)
//   then `disc_minibatches` steps of BCE with expert samples labelled 1, policy samples 0:
//              L_D = -mean log D(s_E, a_E) - mean log(1 - D(s, a))
// Expert (s, a) come from Context::demonstrations (HDF5) through the prior's loader, as the
// reference loads them (docs/reference/paper.md, PPO and GAIL): N(0, expert_action_noise^2) added once
// to the raw actions, clipped to the file's bounds, mapped to [-1, 1], so that the discriminator
// cannot tell expert from policy by the keyboard's grid. Each discriminator step also reports
// its accuracy on the expert (D > 0.5) and policy (D < 0.5) samples.
#pragma once

#include <memory>

#include "ppo.h"

namespace priorlab::agents {

// The generator's reward from D. log_d is the reference's and the default. It is negative at
// every step, so an episode that ends early (a collision) collects less penalty than one that
// drives on: a survival bias against the task. minus_log_one_minus_d is positive at every step,
// the opposite bias; offered to test that cause (docs/agents.md, docs/results).
enum class GailReward { log_d, minus_log_one_minus_d };
GailReward parse_gail_reward(const std::string& name);
torch::Tensor gail_reward(const torch::Tensor& d, GailReward form = GailReward::log_d);

// GAIL's settings: the rows of GailConfig::parameters (gail.cpp) give each field its default,
// range and meaning.
struct GailConfig {
  nlohmann::json generator;  // a ppo config (its defaults apply)
  double disc_lr, disc_beta1, disc_max_grad_norm, expert_action_noise;
  int disc_minibatches, disc_batch;
  std::string reward;
  static const Parameters<GailConfig>& parameters();
};

class Gail : public Agent {
 public:
  static std::string schema();
  Gail(const nlohmann::json& config, const Context& context);

  void act(const void* obs, ActMode mode, float* action) override { generator_->act(obs, mode, action); }
  Metrics observe(const Transition& transition) override { return generator_->observe(transition); }
  void save(const std::string& dir) const override { generator_->save(dir); }
  void load(const std::string& dir) override { generator_->load(dir); }
  void save_policy(const std::string& dir) const override { generator_->save_policy(dir); }
  void load_policy(const std::string& dir) override { generator_->load_policy(dir); }
  std::map<std::string, double> profile() const override { return generator_->profile(); }
  void reset_profile() override { generator_->reset_profile(); }

  long expert_samples() const { return expert_obs_raw_.size(0); }
  const torch::Tensor& expert_actions() const { return expert_action_; }  // normalised, noised
  // D(s, a) for network inputs.
  Ppo& generator() { return *generator_; }
  std::vector<torch::Tensor> all_parameters() const;

 private:
  Gail(const nlohmann::json& config, const GailConfig& settings, const Context& context);
  NamedState named_state() const;  // what discriminator.pt keeps
  // What the generator calls around its updates.
  class Hooks : public RolloutHooks {
   public:
    explicit Hooks(Gail& gail) : gail_(gail) {}
    void relabel(Rollout& rollout) override { gail_.relabel(rollout); }
    Metrics after_update(const Rollout& rollout) override { return gail_.train_discriminator(rollout); }
    void save(const std::string& dir) const override { gail_.save_discriminator(dir); }
    void load(const std::string& dir) override { gail_.load_discriminator(dir); }

   private:
    Gail& gail_;
  };

  void relabel(Rollout& rollout);
  Metrics train_discriminator(const Rollout& rollout);
  void save_discriminator(const std::string& dir) const;
  void load_discriminator(const std::string& dir);

  nlohmann::json config_;
  Hooks hooks_{*this};
  nn::QNetwork disc_{nullptr};
  std::unique_ptr<torch::optim::Adam> disc_opt_;
  torch::Tensor expert_obs_raw_, expert_action_;  // CPU: environment layout / normalised
  int disc_minibatches_, disc_batch_;
  double max_grad_norm_;
  GailReward reward_;
  std::unique_ptr<Ppo> generator_;
};

}  // namespace priorlab::agents
