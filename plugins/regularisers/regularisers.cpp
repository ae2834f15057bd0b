#include "regularisers.h"

#include <stdexcept>

#include "priorlab/torch/archive_file.h"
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

const Parameters<ValuePenaltyConfig>& ValuePenaltyConfig::parameters() {
  static const Parameters<ValuePenaltyConfig> table = [] {
    Parameters<ValuePenaltyConfig> p("value_penalty");
    p.number("alpha", &ValuePenaltyConfig::alpha, 0.002, Range::at_least(0),
             "Weight of the KL penalty (fixed; the reference code's 0.002)");
    return p;
  }();
  return table;
}

std::string ValuePenalty::schema() {
  nlohmann::json s = ValuePenaltyConfig::parameters().schema(
      "value_penalty",
      "alpha KL(pi || pi_E) subtracted from the V target and added to the actor loss (paper Sec. IV-A, Eq. "
      "7-8). Needs an expert prior.");
  s["x-priorlab-needs"] = {"prior"};
  return s.dump();
}

ValuePenalty::ValuePenalty(const nlohmann::json& config, const Context& context)
    : alpha_(ValuePenaltyConfig::parameters().bind(config).alpha) {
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

const Parameters<PolicyConstraintConfig>& PolicyConstraintConfig::parameters() {
  static const Parameters<PolicyConstraintConfig> table = [] {
    using C = PolicyConstraintConfig;
    Parameters<C> p("policy_constraint");
    p.number("epsilon", &C::epsilon, 0.8, Range::at_least(0), "KL tolerance eps (nats)");
    p.number("initial_multiplier", &C::initial_multiplier, 0.01, Range::above(0), "lambda at the start");
    p.number("lr", &C::lr, 0.0003, Range::above(0), "Adam learning rate of log lambda");
    p.number("beta1", &C::beta1, 0.5, Range::between(0, 1), "Adam beta1 of log lambda");
    return p;
  }();
  return table;
}

std::string PolicyConstraint::schema() {
  nlohmann::json s = PolicyConstraintConfig::parameters().schema(
      "policy_constraint",
      "KL(pi || pi_E) <= eps as a Lagrangian with a learned multiplier (paper Sec. IV-B, Eq. 9-11): actor "
      "loss mean(lambda (KL - eps) - minQ); lambda by dual gradient descent on log lambda with loss lambda * "
      "stopgrad(eps - KL). Needs an expert prior.");
  s["x-priorlab-needs"] = {"prior"};
  return s.dump();
}

PolicyConstraint::PolicyConstraint(const nlohmann::json& config, const Context& context)
    : PolicyConstraint(PolicyConstraintConfig::parameters().bind(config), context) {}

PolicyConstraint::PolicyConstraint(const PolicyConstraintConfig& c, const Context& context)
    : epsilon_(c.epsilon), lambda_(c.initial_multiplier, c.lr, c.beta1, device_of(context)) {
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
  priorlab::nn::save_archive_file(archive, file_of(dir, "policy_constraint.pt"));
}

void PolicyConstraint::load(const std::string& dir) {
  torch::serialize::InputArchive archive;
  archive.load_from(file_of(dir, "policy_constraint.pt"));
  lambda_.load(archive, "log_lambda");
}

// ---- entropy ------------------------------------------------------------------------------

const Parameters<EntropyConfig>& EntropyConfig::parameters() {
  static const Parameters<EntropyConfig> table = [] {
    using C = EntropyConfig;
    Parameters<C> p("entropy");
    p.number("initial_temperature", &C::initial_temperature, 0.2, Range::above(0), "T at the start");
    p.boolean("learn_temperature", &C::learn_temperature, true,
              "Tune T towards the target entropy (false: T fixed)");
    p.optional_number("target_entropy", &C::target_entropy, Range::any(), "H_target in nats; null: -dim(A)");
    p.boolean("squashed", &C::squashed, true, "Use the tanh-squashed policy (SAC); false: plain Gaussian");
    p.number("lr", &C::lr, 0.0003, Range::above(0), "Adam learning rate of log T");
    p.number("beta1", &C::beta1, 0.5, Range::between(0, 1), "Adam beta1 of log T");
    return p;
  }();
  return table;
}

std::string Entropy::schema() {
  return EntropyConfig::parameters()
      .schema(
          "entropy",
          "SAC's entropy bonus with automatic temperature: V target minQ - T log pi, actor loss mean(T log "
          "pi - minQ), temperature loss -log T * stopgrad(log pi + H_target). Uses the tanh-squashed "
          "policy.")
      .dump();
}

Entropy::Entropy(const nlohmann::json& config, const Context& context)
    : Entropy(EntropyConfig::parameters().bind(config), context) {}

Entropy::Entropy(const EntropyConfig& c, const Context& context)
    : learn_(c.learn_temperature),
      squashed_(c.squashed),
      target_entropy_(c.target_entropy
                          ? *c.target_entropy
                          : -static_cast<double>(context.env_spec ? context.env_spec->action_dim : 1)),
      temperature_(c.initial_temperature, c.lr, c.beta1, device_of(context)) {}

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
  priorlab::nn::save_archive_file(archive, file_of(dir, "entropy.pt"));
}

void Entropy::load(const std::string& dir) {
  torch::serialize::InputArchive archive;
  archive.load_from(file_of(dir, "entropy.pt"));
  temperature_.load(archive, "log_temperature");
}

}  // namespace priorlab::regularisers
