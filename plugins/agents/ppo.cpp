#include "ppo.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "priorlab/torch/archive_file.h"
#include "priorlab/torch/gaussian.h"
#include "priorlab/torch/observations.h"
#include "priorlab/torch/threads.h"

namespace priorlab::agents {

namespace fs = std::filesystem;

torch::Tensor generalised_advantages(const torch::Tensor& reward, const torch::Tensor& value,
                                     const torch::Tensor& next_value, const torch::Tensor& terminated,
                                     const torch::Tensor& done, double gamma, double lambda) {
  auto r = reward.to(torch::kCPU, torch::kFloat64).contiguous(),
       v = value.to(torch::kCPU, torch::kFloat64).contiguous();
  auto nv = next_value.to(torch::kCPU, torch::kFloat64).contiguous();
  auto term = terminated.to(torch::kCPU, torch::kFloat64).contiguous(),
       d = done.to(torch::kCPU, torch::kFloat64).contiguous();
  const std::int64_t n = r.size(0);
  auto adv = torch::zeros({n}, torch::kFloat64);
  const double *pr = r.data_ptr<double>(), *pv = v.data_ptr<double>(), *pnv = nv.data_ptr<double>();
  const double *pt = term.data_ptr<double>(), *pd = d.data_ptr<double>();
  double* pa = adv.data_ptr<double>();
  double last = 0;
  for (std::int64_t t = n - 1; t >= 0; --t) {
    const double delta = pr[t] + gamma * pnv[t] * (1.0 - pt[t]) - pv[t];
    last = delta + gamma * lambda * (1.0 - pd[t]) * last;
    pa[t] = last;
  }
  return adv.to(torch::kFloat32);
}

torch::Tensor clipped_surrogate_loss(const torch::Tensor& log_prob, const torch::Tensor& old_log_prob,
                                     const torch::Tensor& advantage, double clip) {
  auto ratio = torch::exp(log_prob - old_log_prob);
  return -torch::min(ratio * advantage, torch::clamp(ratio, 1.0 - clip, 1.0 + clip) * advantage).mean();
}

const Parameters<PpoConfig>& PpoConfig::parameters() {
  static const Parameters<PpoConfig> table = [] {
    using C = PpoConfig;
    Parameters<C> p("ppo");
    p.number("gamma", &C::gamma, 0.99, Range::between(0, 1), "Discount factor");
    p.number("gae_lambda", &C::gae_lambda, 0.95, Range::between(0, 1), "GAE lambda");
    p.number("clip", &C::clip, 0.2, Range::above(0), "Surrogate clip range c");
    p.integer("epochs", &C::epochs, 10, Range::at_least(1), "Passes over each rollout");
    p.integer("minibatch", &C::minibatch, 32, Range::at_least(1), "Minibatch size");
    p.integer("horizon", &C::horizon, 512L, Range::at_least(1), "Transitions per rollout (per update)");
    p.number("entropy_coef", &C::entropy_coef, 0.01, Range::at_least(0),
             "Weight c_H of the entropy bonus (entropy of the pre-squash Gaussian)");
    p.number("lr", &C::lr, 0.0003, Range::above(0), "Adam learning rate of actor and critic");
    p.number("beta1", &C::beta1, 0.9, Range::between(0, 1),
             "Adam beta1 of actor and critic (Keras' 0.9, as the reference code has it)");
    p.number("max_grad_norm", &C::max_grad_norm, 5.0, Range::above(0),
             "Gradient-norm clip of actor and critic");
    p.boolean("normalise_advantages", &C::normalise_advantages, true,
              "Advantages to zero mean and unit std per rollout");
    return p;
  }();
  return table;
}

std::string Ppo::schema() {
  nlohmann::json s = PpoConfig::parameters().schema("ppo",
                                                    "PPO with the clipped surrogate and GAE (the paper's PPO "
                                                    "baseline); tanh-squashed Gaussian policy and a "
                                                    "V network.");
  // The conformance harness's small sizes (a rollout and its updates in well under a second).
  s["x-priorlab-conformance"] = {{"horizon", 64}, {"epochs", 2}, {"minibatch", 16}};
  return s.dump();
}

Ppo::Ppo(const nlohmann::json& config, const Context& context, RolloutHooks* hooks)
    : Ppo(config, PpoConfig::parameters().bind(config), context, hooks) {}

Ppo::Ppo(const nlohmann::json& config, const PpoConfig& c, const Context& context, RolloutHooks* hooks)
    : config_(config),
      spec_(*context.env_spec),
      device_(device_of(context)),
      layout_(nn::layout_of(*context.env_spec)),
      hooks_(hooks),
      gamma_(c.gamma),
      lambda_(c.gae_lambda),
      clip_(c.clip),
      entropy_coef_(c.entropy_coef),
      max_grad_norm_(c.max_grad_norm),
      epochs_(c.epochs),
      minibatch_(c.minibatch),
      horizon_(c.horizon),
      normalise_advantages_(c.normalise_advantages),
      rng_(context.seed) {
  nn::configure_threads(context.threads);
  torch::manual_seed(context.seed);
  policy_ = nn::GaussianPolicy(layout_, spec_.action_dim, true);
  v_ = nn::VNetwork(layout_);
  policy_->to(device_);
  v_->to(device_);
  const double lr = c.lr, beta1 = c.beta1;
  policy_opt_ = make_adam(policy_->parameters(), lr, beta1, "ppo's policy network");
  v_opt_ = make_adam(v_->parameters(), lr, beta1, "ppo's value network");

  std::vector<std::int64_t> shape{horizon_};
  shape.insert(shape.end(), spec_.obs_shape.begin(), spec_.obs_shape.end());
  auto raw_type = spec_.obs_dtype == DType::uint8 ? torch::kUInt8 : torch::kFloat32;
  obs_raw_ = torch::zeros(shape, raw_type);
  boot_raw_ = torch::zeros(shape, raw_type);
  has_boot_.assign(horizon_, 0);
  const std::int64_t a = spec_.action_dim;
  u_ = torch::zeros({horizon_, a});
  action_ = torch::zeros({horizon_, a});
  log_prob_ = torch::zeros({horizon_});
  reward_ = torch::zeros({horizon_});
  terminated_ = torch::zeros({horizon_});
  truncated_ = torch::zeros({horizon_});
  last_action_.resize(a);
  last_u_.resize(a);
}

std::vector<torch::Tensor> Ppo::all_parameters() const {
  std::vector<torch::Tensor> out;
  for (const auto& p : policy_->parameters()) out.push_back(p.detach().cpu());
  for (const auto& p : v_->parameters()) out.push_back(p.detach().cpu());
  return out;
}

void Ppo::act(const void* obs, ActMode mode, float* action) {
  torch::NoGradGuard no_grad;
  const int a = spec_.action_dim;
  auto x = nn::observations_to_tensor(layout_, obs, 1).to(device_);
  auto dist = policy_->forward(x);
  if (mode == ActMode::deterministic) {
    auto out = torch::tanh(dist.mean).cpu().contiguous();
    std::copy(out.data_ptr<float>(), out.data_ptr<float>() + a, action);
    return;
  }
  auto noise = torch::empty({1, a});
  rng_.normal_(noise);
  auto u = dist.mean + dist.std * noise.to(device_);
  auto logp = nn::tanh_log_prob(u, dist.mean, dist.std).cpu();
  auto out = torch::tanh(u).cpu().contiguous();
  auto uc = u.cpu().contiguous();
  std::copy(out.data_ptr<float>(), out.data_ptr<float>() + a, action);
  std::copy(out.data_ptr<float>(), out.data_ptr<float>() + a, last_action_.begin());
  std::copy(uc.data_ptr<float>(), uc.data_ptr<float>() + a, last_u_.begin());
  last_log_prob_ = logp.item<float>();
  have_last_ = true;
}

Metrics Ppo::observe(const Transition& t) {
  const int a = spec_.action_dim;
  const std::size_t bytes = spec_.obs_bytes();
  std::memcpy(static_cast<unsigned char*>(obs_raw_.data_ptr()) + n_ * bytes, t.obs, bytes);
  float* u = u_.data_ptr<float>() + n_ * a;
  bool same = have_last_ && std::equal(last_action_.begin(), last_action_.end(), t.action);
  if (same) {
    std::copy(last_u_.begin(), last_u_.end(), u);
    log_prob_.data_ptr<float>()[n_] = last_log_prob_;
  } else {
    // An action we did not sample (a demonstrator, a test): its pre-image and log-probability.
    torch::NoGradGuard no_grad;
    for (int i = 0; i < a; ++i) u[i] = std::atanh(std::clamp(t.action[i], -1.0f + 1e-6f, 1.0f - 1e-6f));
    auto dist = policy_->forward(nn::observations_to_tensor(layout_, t.obs, 1).to(device_));
    auto ut = u_.narrow(0, n_, 1).to(device_);
    log_prob_.data_ptr<float>()[n_] = nn::tanh_log_prob(ut, dist.mean, dist.std).cpu().item<float>();
  }
  have_last_ = false;
  std::copy(t.action, t.action + a, action_.data_ptr<float>() + n_ * a);
  reward_.data_ptr<float>()[n_] = static_cast<float>(t.reward);
  terminated_.data_ptr<float>()[n_] = t.terminated ? 1.0f : 0.0f;
  truncated_.data_ptr<float>()[n_] = t.truncated ? 1.0f : 0.0f;
  const bool done = t.terminated || t.truncated;
  // V(s') is needed where s' is not the next stored s: truncations and the rollout's last step.
  has_boot_[n_] = !t.terminated && (t.truncated || n_ == horizon_ - 1);
  if (has_boot_[n_])
    std::memcpy(static_cast<unsigned char*>(boot_raw_.data_ptr()) + n_ * bytes, t.next_obs, bytes);
  (void)done;
  ++n_;
  ++transitions_;
  if (n_ < horizon_) return {};
  return update_clock_.time([&] { return update(); });
}

torch::Tensor Ppo::values_of(const torch::Tensor& obs) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> parts;
  for (std::int64_t i = 0; i < obs.size(0); i += 256)
    parts.push_back(v_->forward(obs.slice(0, i, std::min(i + 256, obs.size(0)))));
  return torch::cat(parts).cpu();
}

Metrics Ppo::update() {
  const std::int64_t n = horizon_;
  Rollout rollout;
  rollout.obs = nn::to_network_input(layout_, obs_raw_.to(device_)).contiguous();
  rollout.action = action_.to(device_);
  rollout.reward = reward_.clone();
  auto value = values_of(rollout.obs);
  auto next_value = torch::zeros({n});
  std::vector<std::int64_t> boot;
  for (std::int64_t t = 0; t < n; ++t)
    if (has_boot_[t]) boot.push_back(t);
  if (!boot.empty()) {
    auto idx = torch::tensor(boot, torch::kInt64);
    auto bv =
        values_of(nn::to_network_input(layout_, boot_raw_.index_select(0, idx).to(device_)).contiguous());
    next_value.index_copy_(0, idx, bv);
  }
  {
    float* nv = next_value.data_ptr<float>();
    const float* v = value.data_ptr<float>();
    const float* term = terminated_.data_ptr<float>();
    const float* trunc = truncated_.data_ptr<float>();
    for (std::int64_t t = 0; t + 1 < n; ++t)
      if (!has_boot_[t] && term[t] == 0 && trunc[t] == 0) nv[t] = v[t + 1];
  }
  if (hooks_) hooks_->relabel(rollout);
  auto done = torch::clamp(terminated_ + truncated_, 0, 1);
  auto adv = generalised_advantages(rollout.reward, value, next_value, terminated_, done, gamma_, lambda_);
  auto returns = (adv + value).to(device_);
  if (normalise_advantages_) adv = (adv - adv.mean()) / (adv.std() + 1e-8);
  adv = adv.to(device_);
  auto u = u_.to(device_), old_logp = log_prob_.to(device_);

  double pi_loss_sum = 0, v_loss_sum = 0, entropy_sum = 0;
  int steps = 0;
  for (int epoch = 0; epoch < epochs_; ++epoch) {
    auto perm = torch::randperm(n, rng_.torch_gen, torch::TensorOptions().dtype(torch::kInt64)).to(device_);
    for (std::int64_t start = 0; start < n; start += minibatch_) {
      auto idx = perm.slice(0, start, std::min<std::int64_t>(start + minibatch_, n));
      auto obs = rollout.obs.index_select(0, idx);
      auto dist = policy_->forward(obs);
      auto logp = nn::tanh_log_prob(u.index_select(0, idx), dist.mean, dist.std);
      auto entropy = nn::gaussian_entropy(dist.std).mean();
      auto pi_loss =
          clipped_surrogate_loss(logp, old_logp.index_select(0, idx), adv.index_select(0, idx), clip_) -
          entropy_coef_ * entropy;
      policy_opt_->zero_grad();
      pi_loss.backward();
      torch::nn::utils::clip_grad_norm_(policy_->parameters(), max_grad_norm_);
      policy_opt_->step();
      auto v_loss = 0.5 * (v_->forward(obs) - returns.index_select(0, idx)).pow(2).mean();
      v_opt_->zero_grad();
      v_loss.backward();
      torch::nn::utils::clip_grad_norm_(v_->parameters(), max_grad_norm_);
      v_opt_->step();
      pi_loss_sum += pi_loss.item<double>();
      v_loss_sum += v_loss.item<double>();
      entropy_sum += entropy.item<double>();
      ++steps;
    }
  }
  ++updates_;
  Metrics m{{"policy_loss", pi_loss_sum / steps},
            {"value_loss", v_loss_sum / steps},
            {"entropy", entropy_sum / steps},
            {"updates", static_cast<double>(updates_)},
            {"rollout_reward", rollout.reward.mean().item<double>()}};
  if (hooks_)
    for (const auto& [k, v] : hooks_->after_update(rollout)) m[k] = v;
  n_ = 0;
  std::fill(has_boot_.begin(), has_boot_.end(), 0);
  return m;
}

NamedState Ppo::named_state() const {
  return {{{"policy", policy_.ptr().get()}, {"v", v_.ptr().get()}},
          {{"policy_adam", policy_opt_.get()}, {"v_adam", v_opt_.get()}}};
}

void Ppo::save(const std::string& dir) const {
  fs::create_directories(dir);
  torch::serialize::OutputArchive archive;
  named_state().save(archive);
  rng_.save_torch(archive);
  // The rollout collected so far (only its first n rows matter).
  archive.write("obs", obs_raw_.narrow(0, 0, n_).clone());
  archive.write("boot", boot_raw_.narrow(0, 0, n_).clone());
  archive.write(
      "has_boot",
      torch::tensor(std::vector<std::int64_t>(has_boot_.begin(), has_boot_.begin() + n_), torch::kInt64));
  for (auto [name, t] : {std::pair<const char*, const torch::Tensor*>{"u", &u_},
                         {"action", &action_},
                         {"log_prob", &log_prob_},
                         {"reward", &reward_},
                         {"terminated", &terminated_},
                         {"truncated", &truncated_}})
    archive.write(name, t->narrow(0, 0, n_).clone());
  priorlab::nn::save_archive_file(archive, (fs::path(dir) / "ppo.pt").string());
  write_json((fs::path(dir) / "ppo.json").string(), {{"n", n_},
                                                     {"updates", updates_},
                                                     {"transitions", transitions_},
                                                     {"std_rng", rng_.save_std()},
                                                     {"config", config_}});
  if (hooks_) hooks_->save(dir);
}

void Ppo::save_policy(const std::string& dir) const { save_policy_file(dir, *policy_); }

void Ppo::load_policy(const std::string& dir) { load_policy_file(dir, *policy_, device_); }

void Ppo::load(const std::string& dir) {
  nlohmann::json state = read_json((fs::path(dir) / "ppo.json").string());
  torch::serialize::InputArchive archive;
  archive.load_from((fs::path(dir) / "ppo.pt").string(), device_);
  named_state().load(archive);
  rng_.load_torch(archive);
  n_ = state.at("n").get<long>();
  updates_ = state.at("updates").get<long>();
  transitions_ = state.at("transitions").get<long>();
  rng_.load_std(state.at("std_rng"));
  // A fresh tensor per read: InputArchive::read into a defined tensor set_()s it in place.
  auto read = [&archive](const char* name) {
    torch::Tensor t;
    archive.read(name, t);
    return t.cpu();
  };
  obs_raw_.narrow(0, 0, n_).copy_(read("obs"));
  boot_raw_.narrow(0, 0, n_).copy_(read("boot"));
  auto has_boot = read("has_boot");
  std::fill(has_boot_.begin(), has_boot_.end(), 0);
  for (long i = 0; i < n_; ++i) has_boot_[i] = static_cast<std::uint8_t>(has_boot[i].item<std::int64_t>());
  for (auto [name, dst] : {std::pair<const char*, torch::Tensor*>{"u", &u_},
                           {"action", &action_},
                           {"log_prob", &log_prob_},
                           {"reward", &reward_},
                           {"terminated", &terminated_},
                           {"truncated", &truncated_}})
    dst->narrow(0, 0, n_).copy_(read(name));
  have_last_ = false;
  if (hooks_) hooks_->load(dir);
}

}  // namespace priorlab::agents
