// The regulariser interface (paper Sec. IV): what turns the agent's policy pi(.|s) and, where it
// needs one, the expert prior pi_E(.|s) into the two terms an actor-critic adds to its losses
//   V target:    V_hat(s) = min(Q1, Q2)(s, a~) - value_term(s)        (no gradient)
//   actor loss:  L_pi     = mean_s( actor_term(s) - min(Q1, Q2)(s, a~) )
// with a~ a fresh reparameterised sample of pi(.|s). SAC's entropy bonus, the value penalty and
// the policy constraint are three regularisers of one actor-critic (docs/agents.md).
//
// Torch-typed: only torch plugins include it. A regulariser owns its own state (the Lagrange
// multiplier, the temperature, their optimisers) and saves and loads it.
#pragma once

#include <string>

#include <ATen/core/Tensor.h>

#include "priorlab/agent.h"

namespace priorlab {

// One batch of N states as the regulariser sees it. Tensors live on the agent's device.
struct PolicyBatch {
  at::Tensor mean, std;   // (N, A): pi(.|s) before any squashing; carry the policy's gradient
  at::Tensor log_prob;    // (N): log pi(a~|s) of the sample (tanh-corrected when squashed)
  at::Tensor prior_mean;  // (N, A): pi_E(.|s), cached per stored state; undefined without a prior
  at::Tensor prior_std;
};

struct RegulariserTerms {
  at::Tensor value;    // (N), detached: subtracted from min Q in the V target
  at::Tensor actor;    // (N), with gradient: added to -min Q in the actor loss
  at::Tensor measure;  // (N), detached: what the regulariser's own update reads (KL or log-prob)
};

class Regulariser {
 public:
  virtual ~Regulariser() = default;
  // Whether the agent should use the tanh-squashed policy (SAC) or the plain Gaussian (the
  // expert-prior agents, whose KL to pi_E is analytic only without squashing).
  virtual bool squashed_policy() const = 0;
  virtual bool needs_prior() const = 0;
  virtual RegulariserTerms terms(const PolicyBatch& batch) = 0;
  // One step of the regulariser's own parameters (multiplier, temperature) after the agent's
  // gradient step; returns its metrics (e.g. {"lambda": ...}).
  virtual Metrics update(const RegulariserTerms& terms) = 0;
  virtual void save(const std::string& dir) const = 0;
  virtual void load(const std::string& dir) = 0;
};

}  // namespace priorlab
