#include "regularisers.h"

#include <stdexcept>

#include "priorlab/torch/fused_adam.h"
#include "priorlab/torch/gaussian.h"

namespace priorlab::regularisers {

namespace {

torch::Device device_of(const Context& context) { return torch::Device(context.device); }

void require_prior(const char* name, const Context& context) {
  if (!context.prior)
    throw std::runtime_error(std::string(name) +
                             " needs an expert prior, and the agent got none (Context::prior is empty: "
                             "add a prior stage to the manifest, or --prior to priorlab bench)");
}

void require_prior(const char* name, const PolicyBatch& batch) {
  if (!batch.prior_mean.defined() || !batch.prior_std.defined())
    throw std::runtime_error(std::string(name) + ": the batch carries no prior answers");
}

std::string file_of(const std::string& dir, const char* name) { return dir + "/" + name; }

}  // namespace

LogScalar::LogScalar(double initial, double lr, double beta1, const torch::Device& device) {
  log_ = torch::full({1}, std::log(initial), torch::TensorOptions().device(device)).requires_grad_(true);
  optimiser_ =
      std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{log_}, nn::keras_adam(lr, beta1));
}

torch::Tensor LogScalar::value() const { return log_.detach().exp(); }

void LogScalar::step(const torch::Tensor& loss) {
  optimiser_->zero_grad();
  loss.backward();
  optimiser_->step();
}

void LogScalar::save(torch::serialize::OutputArchive& archive, const std::string& name) const {
  archive.write(name, log_.detach().cpu());
  torch::serialize::OutputArchive optim;
  optimiser_->save(optim);
  archive.write(name + "_adam", optim);
}

void LogScalar::load(torch::serialize::InputArchive& archive, const std::string& name) {
  torch::Tensor saved;
  archive.read(name, saved);
  {
    torch::NoGradGuard no_grad;
    log_.copy_(saved);
  }
  torch::serialize::InputArchive optim;
  archive.read(name + "_adam", optim);
  optimiser_->load(optim);
}

// ---- value_penalty ------------------------------------------------------------------------

const char* ValuePenalty::schema() {
  return R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "title": "value_penalty",
  "x-priorlab-needs": ["prior"],
  "description": "alpha KL(pi || pi_E) subtracted from the V target and added to the actor loss (paper Sec. IV-A, Eq. 7-8). Needs an expert prior.",
  "type": "object", "additionalProperties": false,
  "properties": {
    "alpha": {"type": "number", "minimum": 0, "default": 0.002,
              "description": "Weight of the KL penalty (fixed; the reference code's 0.002)"}
  }
})json";
}

ValuePenalty::ValuePenalty(const nlohmann::json& config, const Context& context)
    : alpha_(config.at("alpha").get<double>()) {
  require_prior("value_penalty", context);
}

RegulariserTerms ValuePenalty::terms(const PolicyBatch& batch) {
  require_prior("value_penalty", batch);
  auto kl = nn::gaussian_kl(batch.mean, batch.std, batch.prior_mean, batch.prior_std);
  auto actor = alpha_ * kl;
  return {actor.detach(), actor, kl.detach()};
}

Metrics ValuePenalty::update(const RegulariserTerms& terms) {
  return {{"kl", terms.measure.mean().item<double>()}};
}

// ---- policy_constraint --------------------------------------------------------------------

const char* PolicyConstraint::schema() {
  return R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "title": "policy_constraint",
  "x-priorlab-needs": ["prior"],
  "description": "KL(pi || pi_E) <= eps as a Lagrangian with a learned multiplier (paper Sec. IV-B, Eq. 9-11): actor loss mean(lambda (KL - eps) - minQ); lambda by dual gradient descent on log lambda with loss lambda * stopgrad(eps - KL). Needs an expert prior.",
  "type": "object", "additionalProperties": false,
  "properties": {
    "epsilon": {"type": "number", "minimum": 0, "default": 0.8, "description": "KL tolerance eps (nats)"},
    "initial_multiplier": {"type": "number", "exclusiveMinimum": 0, "default": 0.01,
                           "description": "lambda at the start"},
    "lr": {"type": "number", "exclusiveMinimum": 0, "default": 0.0003, "description": "Adam learning rate of log lambda"},
    "beta1": {"type": "number", "minimum": 0, "maximum": 1, "default": 0.5, "description": "Adam beta1 of log lambda"}
  }
})json";
}

PolicyConstraint::PolicyConstraint(const nlohmann::json& config, const Context& context)
    : epsilon_(config.at("epsilon").get<double>()),
      lambda_(config.at("initial_multiplier").get<double>(), config.at("lr").get<double>(),
              config.at("beta1").get<double>(), device_of(context)) {
  require_prior("policy_constraint", context);
}

RegulariserTerms PolicyConstraint::terms(const PolicyBatch& batch) {
  require_prior("policy_constraint", batch);
  auto kl = nn::gaussian_kl(batch.mean, batch.std, batch.prior_mean, batch.prior_std);
  auto actor = lambda_.value() * (kl - epsilon_);
  return {torch::zeros_like(kl), actor, kl.detach()};
}

Metrics PolicyConstraint::update(const RegulariserTerms& terms) {
  auto kl = terms.measure.mean();
  lambda_.step((lambda_.log().exp() * (epsilon_ - kl)).sum());
  return {{"kl", kl.item<double>()}, {"lambda", multiplier()}};
}

void PolicyConstraint::save(const std::string& dir) const {
  torch::serialize::OutputArchive archive;
  lambda_.save(archive, "log_lambda");
  archive.save_to(file_of(dir, "policy_constraint.pt"));
}

void PolicyConstraint::load(const std::string& dir) {
  torch::serialize::InputArchive archive;
  archive.load_from(file_of(dir, "policy_constraint.pt"));
  lambda_.load(archive, "log_lambda");
}

// ---- entropy ------------------------------------------------------------------------------

const char* Entropy::schema() {
  return R"json({
  "$schema": "http://json-schema.org/draft-07/schema#",
  "title": "entropy",
  "description": "SAC's entropy bonus with automatic temperature: V target minQ - T log pi, actor loss mean(T log pi - minQ), temperature loss -log T * stopgrad(log pi + H_target). Uses the tanh-squashed policy.",
  "type": "object", "additionalProperties": false,
  "properties": {
    "initial_temperature": {"type": "number", "exclusiveMinimum": 0, "default": 0.2, "description": "T at the start"},
    "learn_temperature": {"type": "boolean", "default": true, "description": "Tune T towards the target entropy (false: T fixed)"},
    "target_entropy": {"type": ["number", "null"], "default": null, "description": "H_target in nats; null: -dim(A)"},
    "squashed": {"type": "boolean", "default": true, "description": "Use the tanh-squashed policy (SAC); false: plain Gaussian"},
    "lr": {"type": "number", "exclusiveMinimum": 0, "default": 0.0003, "description": "Adam learning rate of log T"},
    "beta1": {"type": "number", "minimum": 0, "maximum": 1, "default": 0.5, "description": "Adam beta1 of log T"}
  }
})json";
}

Entropy::Entropy(const nlohmann::json& config, const Context& context)
    : learn_(config.at("learn_temperature").get<bool>()),
      squashed_(config.at("squashed").get<bool>()),
      target_entropy_(config.contains("target_entropy") && !config["target_entropy"].is_null()
                          ? config["target_entropy"].get<double>()
                          : -static_cast<double>(context.env_spec ? context.env_spec->action_dim : 1)),
      temperature_(config.at("initial_temperature").get<double>(), config.at("lr").get<double>(),
                   config.at("beta1").get<double>(), device_of(context)) {}

RegulariserTerms Entropy::terms(const PolicyBatch& batch) {
  auto actor = temperature_.value() * batch.log_prob;
  return {actor.detach(), actor, batch.log_prob.detach()};
}

Metrics Entropy::update(const RegulariserTerms& terms) {
  auto log_prob = terms.measure.mean();
  if (learn_) temperature_.step(-(temperature_.log() * (log_prob + target_entropy_)).sum());
  return {{"log_prob", log_prob.item<double>()}, {"temperature", temperature()}};
}

void Entropy::save(const std::string& dir) const {
  torch::serialize::OutputArchive archive;
  temperature_.save(archive, "log_temperature");
  archive.save_to(file_of(dir, "entropy.pt"));
}

void Entropy::load(const std::string& dir) {
  torch::serialize::InputArchive archive;
  archive.load_from(file_of(dir, "entropy.pt"));
  temperature_.load(archive, "log_temperature");
}

}  // namespace priorlab::regularisers
