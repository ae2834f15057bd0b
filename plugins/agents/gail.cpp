#include "gail.h"

#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "priorlab/demo_file.h"
#include "priorlab/schema_defaults.h"
#include "priorlab/torch/archive_file.h"
#include "priorlab/torch/demo_dataset.h"
#include "priorlab/torch/observations.h"

namespace priorlab::agents {

namespace {
// GAIL's discriminator and generator initialisation, torch::manual_seed's seed
// (fixed: changing it changes every result computed with it).
constexpr std::uint64_t initialisation_stream(std::uint64_t seed) { return seed + 1; }
}  // namespace

namespace fs = std::filesystem;

GailReward parse_gail_reward(const std::string& name) {
  if (name == "log_d") return GailReward::log_d;
  if (name == "minus_log_one_minus_d") return GailReward::minus_log_one_minus_d;
  throw std::runtime_error("gail: reward '" + name + "' is not one of log_d, minus_log_one_minus_d");
}

torch::Tensor gail_reward(const torch::Tensor& d, GailReward form) {
  if (form == GailReward::minus_log_one_minus_d) return -torch::log(1.0 - d + 1e-8);
  return torch::log(d + 1e-8);
}

const Parameters<GailConfig>& GailConfig::parameters() {
  static const Parameters<GailConfig> table = [] {
    using C = GailConfig;
    Parameters<C> p("gail");
    p.block("generator", &C::generator, "Config of the ppo generator (the ppo schema; its defaults apply)");
    p.number("disc_lr", &C::disc_lr, 0.0003, Range::above(0), "Discriminator Adam learning rate");
    p.number("disc_beta1", &C::disc_beta1, 0.9, Range::between(0, 1), "Discriminator Adam beta1");
    p.number("disc_max_grad_norm", &C::disc_max_grad_norm, 5.0, Range::above(0),
             "Discriminator gradient-norm clip");
    p.integer("disc_minibatches", &C::disc_minibatches, 16, Range::at_least(0),
              "Discriminator steps after each PPO update");
    p.integer("disc_batch", &C::disc_batch, 32, Range::at_least(1),
              "Expert and policy samples per discriminator step (each)");
    p.choice(
         "reward", &C::reward, "log_d", {"log_d", "minus_log_one_minus_d"},
         "The generator's reward from D: log(D + 1e-8), the reference's (always negative, so ending an "
         "episode early pays), or -log(1 - D + 1e-8) (always positive, so surviving pays); docs/agents.md")
        .annotate("x-priorlab-keyed-when-set", true);
    p.number("expert_action_noise", &C::expert_action_noise, 0.1, Range::at_least(0),
             "Std of the N(0, s^2) noise added once to the raw expert actions before they are clipped and "
             "normalised (the prior's treatment; 0: the raw grid)");
    return p;
  }();
  return table;
}

std::string Gail::schema() {
  nlohmann::json s = GailConfig::parameters().schema(
      "gail",
      "GAIL: the ppo agent as generator, rewarded log(D(s,a) + 1e-8) (or -log(1 - D(s,a) + 1e-8)) by a "
      "discriminator of the Q network's shape with a sigmoid; needs demonstrations.");
  s["x-priorlab-needs"] = {"demos"};
  // The conformance harness's small sizes.
  s["x-priorlab-conformance"] = {{"generator", {{"horizon", 64}, {"epochs", 2}, {"minibatch", 16}}},
                                 {"disc_minibatches", 2}};
  return s.dump();
}

Gail::Gail(const nlohmann::json& config, const Context& context)
    : Gail(config, GailConfig::parameters().bind(config), context) {}

Gail::Gail(const nlohmann::json& config, const GailConfig& c, const Context& context)
    : config_(config),
      disc_minibatches_(c.disc_minibatches),
      disc_batch_(c.disc_batch),
      max_grad_norm_(c.disc_max_grad_norm),
      reward_(parse_gail_reward(c.reward)) {
  if (context.demonstrations.empty())
    throw std::runtime_error(
        "gail needs demonstrations (Context::demonstrations is empty: add a demos stage)");
  const EnvSpec& spec = *context.env_spec;
  // Every demonstration, none held out, through the prior's loader (noise, clip, normalise).
  DemoDataOptions options;
  options.heldout_fraction = 0.0;
  options.action_noise = c.expert_action_noise;
  options.seed = context.seed;
  DemoData data = load_demo_data(context.demonstrations, options);
  const DemoFileInfo& info = data.info;
  if (info.obs_shape != spec.obs_shape || info.obs_dtype != spec.obs_dtype ||
      info.action_dim() != spec.action_dim)
    throw std::runtime_error(context.demonstrations +
                             ": observations or actions do not match the environment " + spec.name);
  const std::int64_t total = data.train.samples;
  if (total == 0) throw std::runtime_error(context.demonstrations + ": no demonstrated steps");
  std::vector<std::int64_t> shape{total};
  shape.insert(shape.end(), spec.obs_shape.begin(), spec.obs_shape.end());
  expert_obs_raw_ = torch::empty(shape, spec.obs_dtype == DType::uint8 ? torch::kUInt8 : torch::kFloat32);
  expert_action_ = torch::empty({total, static_cast<std::int64_t>(spec.action_dim)});
  std::memcpy(expert_obs_raw_.data_ptr(), data.train.obs.data(), data.train.obs.size());
  std::memcpy(expert_action_.data_ptr<float>(), data.train.actions.data(),
              data.train.actions.size() * sizeof(float));

  // The generator is built here rather than by the host, so its block gets the ppo schema's
  // defaults here (the host completed only gail's own).
  generator_ = std::make_unique<Ppo>(with_schema_defaults(Ppo::schema(), c.generator), context, &hooks_);
  torch::manual_seed(initialisation_stream(context.seed));
  disc_ = nn::QNetwork(generator_->layout(), spec.action_dim, /*sigmoid=*/true);
  disc_->to(generator_->device());
  disc_opt_ = make_adam(disc_->parameters(), c.disc_lr, c.disc_beta1, "gail's discriminator");
  context.info("gail", "expert data: " + std::to_string(info.episodes) + " episodes, " +
                           std::to_string(total) + " steps");
}

std::vector<torch::Tensor> Gail::all_parameters() const {
  auto out = generator_->all_parameters();
  for (const auto& p : disc_->parameters()) out.push_back(p.detach().cpu());
  return out;
}

void Gail::relabel(Rollout& rollout) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> parts;
  const std::int64_t n = rollout.obs.size(0);
  for (std::int64_t i = 0; i < n; i += 256) {
    const std::int64_t j = std::min(i + 256, n);
    parts.push_back(
        gail_reward(disc_->forward(rollout.obs.slice(0, i, j), rollout.action.slice(0, i, j)), reward_));
  }
  rollout.reward = torch::cat(parts).cpu();
}

Metrics Gail::train_discriminator(const Rollout& rollout) {
  const auto device = generator_->device();
  auto& rng = generator_->rng().std_rng;
  const std::int64_t n = rollout.obs.size(0), m = expert_obs_raw_.size(0);
  std::uniform_int_distribution<std::int64_t> pick_policy(0, n - 1), pick_expert(0, m - 1);
  std::vector<std::int64_t> pi(disc_batch_), ex(disc_batch_);
  auto ones = torch::ones({disc_batch_}, torch::TensorOptions().device(device));
  auto zeros = torch::zeros({disc_batch_}, torch::TensorOptions().device(device));
  double loss_sum = 0, d_expert = 0, d_policy = 0, acc_expert = 0, acc_policy = 0;
  for (int step = 0; step < disc_minibatches_; ++step) {
    for (auto& i : pi) i = pick_policy(rng);
    for (auto& i : ex) i = pick_expert(rng);
    auto pi_idx = torch::tensor(pi, torch::kInt64), ex_idx = torch::tensor(ex, torch::kInt64);
    auto pi_dev = pi_idx.to(device);
    auto expert_obs =
        nn::to_network_input(generator_->layout(), expert_obs_raw_.index_select(0, ex_idx).to(device));
    auto de = disc_->forward(expert_obs, expert_action_.index_select(0, ex_idx).to(device));
    auto dp = disc_->forward(rollout.obs.index_select(0, pi_dev), rollout.action.index_select(0, pi_dev));
    auto loss = torch::binary_cross_entropy(de, ones) + torch::binary_cross_entropy(dp, zeros);
    disc_opt_->zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(disc_->parameters(), max_grad_norm_);
    disc_opt_->step();
    loss_sum += loss.item<double>();
    d_expert += de.mean().item<double>();
    d_policy += dp.mean().item<double>();
    // Accuracy as the discriminator stood for this step's samples (before its update).
    acc_expert += (de > 0.5).to(torch::kFloat32).mean().item<double>();
    acc_policy += (dp < 0.5).to(torch::kFloat32).mean().item<double>();
  }
  const double k = std::max(1, disc_minibatches_);
  return {{"disc_loss", loss_sum / k},
          {"d_expert", d_expert / k},
          {"d_policy", d_policy / k},
          {"disc_accuracy_expert", acc_expert / k},
          {"disc_accuracy_policy", acc_policy / k}};
}

NamedState Gail::named_state() const {
  return {{{"discriminator", disc_.ptr().get()}}, {{"discriminator_adam", disc_opt_.get()}}};
}

void Gail::save_discriminator(const std::string& dir) const {
  torch::serialize::OutputArchive archive;
  named_state().save(archive);
  priorlab::nn::save_archive_file(archive, (fs::path(dir) / "discriminator.pt").string());
}

void Gail::load_discriminator(const std::string& dir) {
  torch::serialize::InputArchive archive;
  archive.load_from((fs::path(dir) / "discriminator.pt").string(), generator_->device());
  named_state().load(archive);
}

}  // namespace priorlab::agents
