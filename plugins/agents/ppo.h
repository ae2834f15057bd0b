// ppo: proximal policy optimisation with the clipped surrogate (the paper's PPO baseline;
// docs/reference/paper.md, PPO and GAIL). Tanh-squashed Gaussian policy and a V network, each with
// its own encoder. Every `horizon` transitions:
//   GAE        delta_t = r_t + gamma V(s'_t) (1 - terminated_t) - V(s_t)
//              A_t     = delta_t + gamma lambda (1 - done_t) A_{t+1},     R_t = A_t + V(s_t)
//              (V(s'_t) of a truncated step is bootstrapped from its stored s'; A normalised)
//   actor      L_pi = -mean min(rho A, clip(rho, 1 - c, 1 + c) A) - c_H mean H(N(mu, sigma)),
//              rho = exp(log pi(u|s) - log pi_old(u|s)), log pi tanh-corrected
//   critic     L_V  = 0.5 mean (V(s) - R)^2
//   `epochs` passes of minibatches, Adam with gradient-norm clipping for each network.
// GAIL reuses this class as its generator through RolloutHooks (composition, not a copy).
#pragma once

#include <memory>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "common.h"
#include "priorlab/abi.h"
#include "priorlab/agent.h"
#include "priorlab/parameters.h"
#include "priorlab/torch/networks.h"

namespace priorlab::agents {

// GAE over one rollout (all (T) tensors). next_value[t] is V(s'_t) (any value where terminated).
// done = terminated or truncated: advantages do not flow across episode ends.
torch::Tensor generalised_advantages(const torch::Tensor& reward, const torch::Tensor& value,
                                     const torch::Tensor& next_value, const torch::Tensor& terminated,
                                     const torch::Tensor& done, double gamma, double lambda);
// -mean min(rho A, clip(rho, 1 - clip, 1 + clip) A)
torch::Tensor clipped_surrogate_loss(const torch::Tensor& log_prob, const torch::Tensor& old_log_prob,
                                     const torch::Tensor& advantage, double clip);

// A finished rollout as hooks see it.
struct Rollout {
  torch::Tensor obs;     // (T, network input) on the device
  torch::Tensor action;  // (T, A) the actions the environment got, in [-1, 1]
  torch::Tensor reward;  // (T) environment rewards; a hook may overwrite them
};

class RolloutHooks {
 public:
  virtual ~RolloutHooks() = default;
  // Before GAE: replace the rewards (GAIL: log(D(s, a) + 1e-8)).
  virtual void relabel(Rollout& rollout) = 0;
  // After the PPO update, with the same rollout (GAIL: discriminator steps).
  virtual Metrics after_update(const Rollout& rollout) = 0;
  virtual void save(const std::string& dir) const = 0;
  virtual void load(const std::string& dir) = 0;
};

// PPO's settings: the rows of PpoConfig::parameters (ppo.cpp) give each field its default,
// range and meaning.
struct PpoConfig {
  double gamma, gae_lambda, clip, entropy_coef, lr, beta1, max_grad_norm;
  int epochs, minibatch;
  long horizon;
  bool normalise_advantages;
  static const Parameters<PpoConfig>& parameters();
};

class Ppo : public Agent {
 public:
  static std::string schema();
  Ppo(const nlohmann::json& config, const Context& context, RolloutHooks* hooks = nullptr);

  void act(const void* obs, ActMode mode, float* action) override;
  Metrics observe(const Transition& transition) override;
  void save(const std::string& dir) const override;
  // The policy network alone (policy.pt).
  void save_policy(const std::string& dir) const override;
  void load_policy(const std::string& dir) override;
  void load(const std::string& dir) override;
  // update_s: the PPO updates with their hooks (GAIL's relabelling and discriminator steps).
  std::map<std::string, double> profile() const override { return {{"update_s", update_clock_.seconds()}}; }
  void reset_profile() override { update_clock_.reset(); }

  std::vector<torch::Tensor> all_parameters() const;
  const nn::ObsLayout& layout() const { return layout_; }
  torch::Device device() const { return device_; }
  RandomStreams& rng() { return rng_; }
  long updates() const { return updates_; }

 private:
  Ppo(const nlohmann::json& config, const PpoConfig& settings, const Context& context, RolloutHooks* hooks);
  Metrics update();
  torch::Tensor values_of(const torch::Tensor& obs);
  NamedState named_state() const;  // what save and load keep in ppo.pt

  nlohmann::json config_;
  const EnvSpec& spec_;
  torch::Device device_;
  nn::ObsLayout layout_;
  RolloutHooks* hooks_;
  double gamma_, lambda_, clip_, entropy_coef_, max_grad_norm_;
  int epochs_, minibatch_;
  long horizon_;
  bool normalise_advantages_;

  nn::GaussianPolicy policy_{nullptr};
  nn::VNetwork v_{nullptr};
  std::unique_ptr<torch::optim::Adam> policy_opt_, v_opt_;
  RandomStreams rng_;

  // The rollout being collected (CPU).
  torch::Tensor obs_raw_;  // (T, *obs_shape) as the environment wrote it
  torch::Tensor u_, action_, log_prob_, reward_, terminated_, truncated_;
  torch::Tensor boot_raw_;  // (T, *obs_shape): s'_t where the rollout cannot read it from s_{t+1}
  std::vector<std::uint8_t> has_boot_;
  long n_ = 0;
  long updates_ = 0, transitions_ = 0;
  // The last explore act(): its pre-squash sample and log-probability.
  std::vector<float> last_action_, last_u_;
  float last_log_prob_ = 0;
  bool have_last_ = false;
  PartClock update_clock_;
};

}  // namespace priorlab::agents
