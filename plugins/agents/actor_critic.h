// actor_critic: the paper's actor-critic (Sec. IV) in the SAC-v1 layout: twin Q networks, a V
// network and a Polyak target V (tau 0.005), a Gaussian policy, and a pluggable regulariser
// (priorlab/torch/regulariser.h) that makes it SAC (entropy), the value-penalty agent or the
// policy-constraint agent. Per update, on a batch (s, a, r, s', d) with a~ ~ pi(.|s) fresh:
//   Q target   y      = r + gamma (1 - terminated) V_target(s')
//   Q loss     L_Qi   = mean (Q_i(s, a) - y)^2,                       i = 1, 2
//   V target   V_hat  = min_i Q_i(s, a~) - value_term(s)               (no gradient)
//   V loss     L_V    = mean (V(s) - V_hat)^2
//   actor loss L_pi   = mean (actor_term(s) - min_i Q_i(s, a~))        (gradient into pi only)
//   then V_target <- tau V + (1 - tau) V_target and the regulariser's own step.
// Q_i(s, a) and Q_i(s, a~) share one pass of Q_i's encoder (QNetwork::encode/head); the prior's
// answers for s come cached from the replay. Warm-up: uniform random actions for the first
// `warmup_steps` transitions, then `updates_per_step` updates per `update_every` transitions.
//
// Two parts make the demonstration-guided baselines that came after the paper (docs/agents.md):
//   demo_ratio > 0 (RLPD, Ball et al. 2023): that share of every batch comes from a second replay
//     holding the demonstrations' transitions (symmetric sampling at 0.5), with critic_layer_norm;
//   imitation_actor = prior_mean (IBRL, Hu et al. 2024): the prior's mean mu_E(s) proposes an
//     action beside the policy's; act() takes the one with the higher min_i Q_i(s, .), and the V
//     target bootstraps from the better of the two:
//       V_hat(s) = max( min_i Q_i(s, a~) - value_term(s),  min_i Q_i(s, mu_E(s)) ),
//     which is IBRL's max over the two proposals in the TD target y = r + gamma V_target(s'),
//     written for this layout's V network.
#pragma once

#include <memory>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "common.h"
#include "priorlab/abi.h"
#include "priorlab/agent.h"
#include "priorlab/parameters.h"
#include "priorlab/prior.h"
#include "priorlab/torch/networks.h"
#include "priorlab/torch/regulariser.h"
#include "replay.h"

namespace priorlab::agents {

// The losses of one update from the networks' outputs (all (N) tensors), as written above.
struct ActorCriticLosses {
  torch::Tensor q_target, v_target;  // y and V_hat, detached
  torch::Tensor q_loss, v_loss, actor_loss;
};
// imitation_q: min_i Q_i(s, mu_E(s)) (N), or undefined (no imitation actor).
ActorCriticLosses actor_critic_losses(const torch::Tensor& q1_data, const torch::Tensor& q2_data,
                                      const torch::Tensor& q1_pi, const torch::Tensor& q2_pi,
                                      const torch::Tensor& v, const torch::Tensor& v_target_next,
                                      const torch::Tensor& reward, const torch::Tensor& terminated,
                                      const RegulariserTerms& terms, double gamma,
                                      const torch::Tensor& imitation_q = {});

// IBRL's choice between the policy's action and the imitation actor's: the index (0 policy, 1
// imitation) of the higher Q, the policy's on a tie.
inline int better_proposal(double q_policy, double q_imitation) { return q_imitation > q_policy ? 1 : 0; }

// The actor-critic's settings: the rows of ActorCriticConfig::parameters (actor_critic.cpp)
// give each field its default, range and meaning.
struct ActorCriticConfig {
  nlohmann::json regulariser;  // the regulariser's block, resolved by the host
  double gamma, tau, lr, beta1;
  int batch_size, frame_channels;
  long replay_capacity, warmup_steps, update_every, updates_per_step;
  bool shared_encoder, cache_prior, critic_layer_norm;
  std::string encoder_precision, imitation_actor;
  double demo_ratio;
  static const Parameters<ActorCriticConfig>& parameters();
};

class ActorCritic : public Agent {
 public:
  static std::string schema();
  // The baselines after the paper as this actor-critic with their parts set (docs/agents.md):
  // rlpd (SAC, half of every batch from the demonstrations, LayerNorm critics) and ibrl (SAC with
  // the prior's mean as the imitation actor). Their schemas are this one's with those defaults,
  // kept in their blocks (so in their keys) rather than left out as the paper's defaults are.
  static std::string rlpd_schema();
  static std::string ibrl_schema();
  // `regulariser` overrides the config's block (tests); otherwise it is built through
  // context.factory.
  ActorCritic(const nlohmann::json& config, const Context& context,
              std::shared_ptr<Regulariser> regulariser = nullptr);

  void act(const void* obs, ActMode mode, float* action) override;
  Metrics observe(const Transition& transition) override;
  void save(const std::string& dir) const override;
  // The policy network alone (policy.pt).
  void save_policy(const std::string& dir) const override;
  void load_policy(const std::string& dir) override;
  void load(const std::string& dir) override;
  // update_s: update() less its prior queries; prior_s: every query of the prior.
  std::map<std::string, double> profile() const override;
  void reset_profile() override;

  // One gradient update on a fresh batch (also what observe() calls).
  Metrics update();

  // Tests and tools.
  const ReplayBuffer& replay() const { return *replay_; }
  const ReplayBuffer* demo_replay() const { return demo_replay_.get(); }
  long demo_rows() const { return demo_rows_; }  // of each batch, the last ones
  const ReplayBatch& last_batch() const { return batch_; }
  nn::GaussianPolicy& policy() { return policy_; }
  nn::QNetwork& q1() { return q1_; }
  nn::QNetwork& q2() { return q2_; }
  std::vector<torch::Tensor> all_parameters() const;
  long updates() const { return updates_; }
  bool squashed() const { return squashed_; }
  // The action sampling path: a sample of pi(.|obs) for a batch of network inputs, with its
  // log-probability (tanh-corrected when squashed) and the pre-squash value u.
  struct Sample {
    torch::Tensor action, log_prob, u;
    nn::GaussianOut dist;
  };
  Sample sample_policy(const torch::Tensor& obs);
  // The reparameterised sample from the policy's output for n states (draws the noise).
  Sample sample_from(nn::GaussianOut dist, std::int64_t n);

 private:
  Metrics sac_update(ReplayBatch& b);
  // Runs two independent lists of an update's work: side by side on two threads, or in turn.
  template <class First, class Second>
  void run_pair(First&& first, Second&& second);
  // The gradients of the three losses, in this order (the bits depend on it).
  void backward_losses(const ActorCriticLosses& l);
  Metrics finish_update(const RegulariserTerms& terms, const ActorCriticLosses& l,
                        const torch::Tensor& q1_data, const torch::Tensor& q2_data, const Sample& pi);
  NamedState named_state() const;  // what save and load keep in networks.pt
  // The constructor's parts, in this order (network initialisation draws from torch's seed):
  // the policy, twin Q, V and target V networks with their optimisers; the replay buffer and
  // the batch tensors an update fills.
  void build_networks(nn::Precision precision);
  void allocate_batches();
  // RLPD: every demonstrated step of Context::demonstrations as a transition of demo_replay_.
  void load_demonstrations();
  // IBRL: the better of the policy's action and the prior's mean for one observation (writes it).
  void choose_with_imitation(const void* obs, const torch::Tensor& x, const torch::Tensor& policy_action,
                             float* action);

 private:
  nlohmann::json config_;
  ActorCriticConfig settings_;
  Context context_;
  const EnvSpec& spec_;
  torch::Device device_;
  nn::ObsLayout layout_;
  std::shared_ptr<Regulariser> regulariser_;
  std::shared_ptr<Prior> prior_;
  bool squashed_, shared_encoder_, cache_prior_;
  bool side_by_side_ = false;  // the update's encoder passes on two threads (sac_update)
  double gamma_, tau_;
  int batch_size_;
  long warmup_, update_every_;

  nn::GaussianPolicy policy_{nullptr};
  nn::QNetwork q1_{nullptr}, q2_{nullptr};
  nn::VNetwork v_{nullptr}, v_target_{nullptr};
  std::unique_ptr<torch::optim::Adam> policy_opt_, q_opt_, v_opt_;

  std::unique_ptr<ReplayBuffer> replay_;
  std::unique_ptr<ReplayBuffer> demo_replay_;  // RLPD's demonstrations
  long demo_rows_ = 0;
  bool imitation_ = false;                     // IBRL's imitation actor: the prior's mean
  long imitation_acts_ = 0, acts_ = 0;         // since the last update's metrics
  std::vector<unsigned char> acted_obs_;       // the last act()'s observation and the prior's
  std::vector<float> acted_mean_, acted_std_;  // answer, which observe() reuses for it
  ReplayBatch batch_;                          // CPU, preallocated
  ReplayBatch device_batch_;                   // on the device (aliases batch_ on the CPU)
  torch::Tensor noise_cpu_, noise_;
  RandomStreams rng_;
  long transitions_ = 0, updates_ = 0;
  std::vector<float> prior_mean_, prior_std_;
  std::vector<unsigned char> prior_obs_;  // uncached prior: the batch in the environment's layout
  PartClock update_clock_, prior_clock_;  // profile(): update() as a whole, and the prior's queries
  double prior_in_updates_s_ = 0;         // the part of prior_clock_ spent inside update()
};

}  // namespace priorlab::agents
