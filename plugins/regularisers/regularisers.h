// The three regularisers of the actor-critic (paper Sec. IV; docs/reference/paper.md, Actor-critic
// with expert prior). KL is the analytic KL(pi || pi_E) of diagonal Gaussians, per state.
//   value_penalty (Sec. IV-A):     V_hat = minQ - alpha KL,   L_pi = mean(alpha KL - minQ)
//   policy_constraint (Sec. IV-B): V_hat = minQ,              L_pi = mean(lambda (KL - eps) - minQ),
//                                  L_lambda = lambda * stopgrad(eps - KL), lambda = exp(log lambda)
//   entropy (SAC):                 V_hat = minQ - T log pi,   L_pi = mean(T log pi - minQ),
//                                  L_T = -log T * stopgrad(log pi + H_target)
#pragma once

#include <memory>
#include <optional>
#include <string>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "priorlab/abi.h"
#include "priorlab/parameters.h"
#include "priorlab/torch/regulariser.h"

namespace priorlab::regularisers {

// A learned scalar kept as its log (lambda or the temperature) with its own Adam.
class LogScalar {
 public:
  LogScalar(double initial, double lr, double beta1, const torch::Device& device);
  torch::Tensor value() const;  // exp(log), detached
  torch::Tensor& log() { return log_; }
  // Descends `loss` (a scalar built from log()).
  void step(const torch::Tensor& loss);
  void save(torch::serialize::OutputArchive& archive, const std::string& name) const;
  void load(torch::serialize::InputArchive& archive, const std::string& name);

 private:
  torch::Tensor log_;
  std::unique_ptr<torch::optim::Adam> optimiser_;
};

// Each regulariser's settings: the rows of its parameters() (regularisers.cpp) give each field
// its default, range and meaning, and its schema and README table come from them.
struct ValuePenaltyConfig {
  double alpha;
  static const Parameters<ValuePenaltyConfig>& parameters();
};
struct PolicyConstraintConfig {
  double epsilon, initial_multiplier, lr, beta1;
  static const Parameters<PolicyConstraintConfig>& parameters();
};
struct EntropyConfig {
  double initial_temperature;
  bool learn_temperature, squashed;
  std::optional<double> target_entropy;  // none: -dim(A)
  double lr, beta1;
  static const Parameters<EntropyConfig>& parameters();
};

class ValuePenalty : public Regulariser {
 public:
  static std::string schema();
  ValuePenalty(const nlohmann::json& config, const Context& context);
  bool squashed_policy() const override { return false; }
  bool needs_prior() const override { return true; }
  RegulariserTerms terms(const PolicyBatch& batch) override;
  Metrics update(const RegulariserTerms& terms) override;
  void save(const std::string&) const override {}  // alpha is fixed: nothing changes
  void load(const std::string&) override {}

 private:
  double alpha_;
};

class PolicyConstraint : public Regulariser {
 public:
  static std::string schema();
  PolicyConstraint(const nlohmann::json& config, const Context& context);
  PolicyConstraint(const PolicyConstraintConfig& config, const Context& context);
  bool squashed_policy() const override { return false; }
  bool needs_prior() const override { return true; }
  RegulariserTerms terms(const PolicyBatch& batch) override;
  Metrics update(const RegulariserTerms& terms) override;
  void save(const std::string& dir) const override;
  void load(const std::string& dir) override;
  double multiplier() const { return lambda_.value().item<double>(); }

 private:
  double epsilon_;
  LogScalar lambda_;
};

class Entropy : public Regulariser {
 public:
  static std::string schema();
  Entropy(const nlohmann::json& config, const Context& context);
  Entropy(const EntropyConfig& config, const Context& context);
  bool squashed_policy() const override { return squashed_; }
  bool needs_prior() const override { return false; }
  RegulariserTerms terms(const PolicyBatch& batch) override;
  Metrics update(const RegulariserTerms& terms) override;
  void save(const std::string& dir) const override;
  void load(const std::string& dir) override;
  double temperature() const { return temperature_.value().item<double>(); }
  double target_entropy() const { return target_entropy_; }

 private:
  bool learn_, squashed_;
  double target_entropy_;
  LogScalar temperature_;
};

}  // namespace priorlab::regularisers
