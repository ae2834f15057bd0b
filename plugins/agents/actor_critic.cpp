#include "actor_critic.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "priorlab/demo_file.h"

#include "priorlab/torch/archive_file.h"
#include "priorlab/torch/gaussian.h"
#include "priorlab/torch/observations.h"
#include "priorlab/torch/onednn_encoder.h"
#include "priorlab/torch/task_pair.h"
#include "priorlab/torch/threads.h"

namespace priorlab::agents {

namespace fs = std::filesystem;

ActorCriticLosses actor_critic_losses(const torch::Tensor& q1_data, const torch::Tensor& q2_data,
                                      const torch::Tensor& q1_pi, const torch::Tensor& q2_pi,
                                      const torch::Tensor& v, const torch::Tensor& v_target_next,
                                      const torch::Tensor& reward, const torch::Tensor& terminated,
                                      const RegulariserTerms& terms, double gamma,
                                      const torch::Tensor& imitation_q) {
  ActorCriticLosses l;
  l.q_target = (reward + gamma * (1.0 - terminated) * v_target_next).detach();
  auto min_q_pi = torch::min(q1_pi, q2_pi);
  // A target: no gradient, whatever a regulariser's value term carries.
  l.v_target = (min_q_pi.detach() - terms.value).detach();
  if (imitation_q.defined()) l.v_target = torch::max(l.v_target, imitation_q.detach());
  // Plain means of squared errors, as the reference's Keras losses (docs/reference/paper.md,
  // Optimisers: no 1/2 factor).
  l.q_loss = (q1_data - l.q_target).pow(2).mean() + (q2_data - l.q_target).pow(2).mean();
  l.v_loss = (v - l.v_target).pow(2).mean();
  l.actor_loss = (terms.actor - min_q_pi).mean();
  return l;
}

const Parameters<ActorCriticConfig>& ActorCriticConfig::parameters() {
  static const Parameters<ActorCriticConfig> table = [] {
    using C = ActorCriticConfig;
    Parameters<C> p("actor_critic");
    p.component("regulariser", &C::regulariser, "entropy", "regulariser",
                "Regulariser block: entropy (SAC, tanh-squashed policy), value_penalty or policy_constraint "
                "(plain Gaussian; need a prior)");
    p.number("gamma", &C::gamma, 0.99, Range::between(0, 1), "Discount factor");
    p.number("tau", &C::tau, 0.005, Range::above_up_to(0, 1), "Polyak rate of the target V");
    p.number("lr", &C::lr, 0.0003, Range::above(0), "Adam learning rate of every network");
    p.number("beta1", &C::beta1, 0.9, Range::between(0, 1),
             "Adam beta1 of every network (Keras' 0.9, as the reference code has it; its log "
             "multiplier/temperature use 0.5)");
    p.integer("batch_size", &C::batch_size, 32, Range::at_least(1), "Transitions per gradient update");
    p.integer("replay_capacity", &C::replay_capacity, 20000L, Range::at_least(1),
              "Transitions the replay holds");
    p.integer("warmup_steps", &C::warmup_steps, 5000L, Range::at_least(0),
              "Transitions with uniform random actions before the first update");
    p.integer("update_every", &C::update_every, 1L, Range::at_least(1),
              "Environment steps per gradient update");
    p.integer("frame_channels", &C::frame_channels, 3, Range::at_least(1),
              "Channels per frame of an image stack (RGB: 3); the replay stores each frame once");
    p.boolean("shared_encoder", &C::shared_encoder, true,
              "One encoder pass per Q network serves Q(s,a) and Q(s,a~) (same result, less work)");
    p.boolean(
        "cache_prior", &C::cache_prior, true,
        "Query the prior once per stored state and cache its answer (same result as querying every batch)");
    p.choice("encoder_precision", &C::encoder_precision, "fp32", {"fp32", "bf16"},
             "Arithmetic of the image encoders' matmuls: fp32, or bf16 operands with float accumulation and "
             "float master weights (opt-in: needs AVX512_BF16 and the onednn backend; changes the learning's "
             "bits, docs/agents.md)")
        .annotate("x-priorlab-keyed-when-set", true);
    // The parts of the baselines after the paper (rlpd, ibrl: docs/agents.md); at their defaults
    // the agent is the paper's, bit for bit, under the same keys.
    p.number("demo_ratio", &C::demo_ratio, 0.0, Range::at_least_below(0, 1),
             "Share of every batch drawn from a replay of the demonstrations (RLPD's symmetric sampling: "
             "0.5); needs demonstrations")
        .annotate("x-priorlab-keyed-when-set", true);
    p.boolean("critic_layer_norm", &C::critic_layer_norm, false,
              "A LayerNorm after each hidden layer of the Q and V heads (RLPD's critics)")
        .annotate("x-priorlab-keyed-when-set", true);
    p.integer("updates_per_step", &C::updates_per_step, 1L, Range::at_least(1),
              "Gradient updates per update step (the update-to-data ratio: the paper's 1, RLPD's own 20)")
        .annotate("x-priorlab-keyed-when-set", true);
    p.choice("imitation_actor", &C::imitation_actor, "none", {"none", "prior_mean"},
             "IBRL: prior_mean proposes the prior's mean beside the policy's action; acting and the V "
             "target take the one with the higher Q (needs a prior)")
        .annotate("x-priorlab-keyed-when-set", true);
    return p;
  }();
  return table;
}

std::string ActorCritic::schema() {
  nlohmann::json s = ActorCriticConfig::parameters().schema(
      "actor_critic",
      "The paper's actor-critic (Sec. IV) in the SAC-v1 layout: twin Q, V, Polyak target V, Gaussian policy, "
      "with a pluggable regulariser: entropy (SAC), value_penalty or policy_constraint (the expert-prior "
      "agents).");
  // The conformance harness's small sizes.
  s["x-priorlab-conformance"] = {{"warmup_steps", 64}, {"batch_size", 16}};
  return s.dump();
}

namespace {
// actor_critic's schema with some defaults changed, those fields then always in the block.
std::string schema_with(const char* name, const char* description, const nlohmann::json& defaults,
                        const nlohmann::json& needs) {
  nlohmann::json s = ActorCriticConfig::parameters().schema(name, description);
  for (const auto& [field, value] : defaults.items()) {
    auto& property = s["properties"][field];
    property["default"] = value;
    property.erase("x-priorlab-keyed-when-set");
  }
  s["x-priorlab-needs"] = needs;
  s["x-priorlab-conformance"] = {{"warmup_steps", 64}, {"batch_size", 16}};
  return s.dump();
}
}  // namespace

std::string ActorCritic::rlpd_schema() {
  return schema_with("rlpd",
                     "RLPD (Ball et al. 2023) on the paper's actor-critic: SAC whose every batch is half "
                     "demonstrations, half "
                     "online data, with LayerNorm critics and no pretraining; needs demonstrations.",
                     {{"demo_ratio", 0.5}, {"critic_layer_norm", true}}, {"demos"});
}

std::string ActorCritic::ibrl_schema() {
  return schema_with(
      "ibrl",
      "IBRL (Hu et al. 2024) on the paper's actor-critic: SAC with the prior's mean as the imitation actor; "
      "acting and the V target take the better of the two actions by Q; needs a prior.",
      {{"imitation_actor", "prior_mean"}}, {"prior"});
}

ActorCritic::ActorCritic(const nlohmann::json& config, const Context& context,
                         std::shared_ptr<Regulariser> regulariser)
    : config_(config),
      settings_(ActorCriticConfig::parameters().bind(config)),
      context_(context),
      spec_(*context.env_spec),
      device_(device_of(context)),
      layout_(nn::layout_of(*context.env_spec)),
      regulariser_(std::move(regulariser)),
      prior_(context.prior),
      gamma_(settings_.gamma),
      tau_(settings_.tau),
      batch_size_(settings_.batch_size),
      warmup_(settings_.warmup_steps),
      update_every_(settings_.update_every),
      rng_(context.seed) {
  nn::configure_threads(context.threads);
  if (!regulariser_) {
    if (!context.factory)
      throw std::runtime_error("actor_critic: no component factory to build the regulariser with");
    nlohmann::json block = settings_.regulariser;
    regulariser_ = std::static_pointer_cast<Regulariser>(
        context.factory->create(ComponentKind::regulariser, block, context));
  }
  if (regulariser_->needs_prior() && !prior_)
    throw std::runtime_error(
        "actor_critic: the regulariser needs an expert prior and Context::prior is empty");
  squashed_ = regulariser_->squashed_policy();
  shared_encoder_ = settings_.shared_encoder;
  cache_prior_ = settings_.cache_prior && prior_ != nullptr;
  imitation_ = settings_.imitation_actor == "prior_mean";
  if (imitation_ && !prior_)
    throw std::runtime_error(
        "actor_critic: imitation_actor prior_mean needs an expert prior (Context::prior is empty)");
  if (imitation_ && !cache_prior_)
    throw std::runtime_error(
        "actor_critic: imitation_actor prior_mean reads the prior's cached answers: cache_prior must be "
        "true");
  if (settings_.demo_ratio > 0 && context.demonstrations.empty())
    throw std::runtime_error(
        "actor_critic: demo_ratio > 0 needs demonstrations (Context::demonstrations is empty: add a demos "
        "stage)");
  if (settings_.demo_ratio > 0 && prior_ && !cache_prior_)
    throw std::runtime_error("actor_critic: demo_ratio > 0 with a prior needs cache_prior true");
  demo_rows_ = static_cast<long>(std::lround(settings_.demo_ratio * settings_.batch_size));
  if (settings_.demo_ratio > 0 && (demo_rows_ < 1 || demo_rows_ >= settings_.batch_size))
    throw std::runtime_error("actor_critic: demo_ratio " + std::to_string(settings_.demo_ratio) +
                             " of batch_size " + std::to_string(settings_.batch_size) +
                             " leaves no demonstration or no online row");
  // With two threads the image networks' encoder passes run two at a time, each on one thread
  // (its small matmuls split poorly between two); every pass computes what it computes alone.
  side_by_side_ = context.threads >= 2 && shared_encoder_ && device_.is_cpu() && layout_.image;
  // ... and then the helper thread is the second thread: torch's ops on this thread stay on one.
  // An OpenMP team of two would spin after each of its regions (libgomp's default wait policy)
  // on the core the helper needs, and the update would take about twice as long.
  if (side_by_side_) at::set_num_threads(1);

  const nn::Precision precision =
      nn::parse_precision(settings_.encoder_precision, "actor_critic: encoder_precision");
  if (precision == nn::Precision::bf16)
    nn::require_bf16_encoders("actor_critic: encoder_precision", layout_.image, device_.is_cpu());

  build_networks(precision);
  allocate_batches();
}

void ActorCritic::build_networks(nn::Precision precision) {
  torch::manual_seed(context_.seed);  // network initialisation only; sampling uses rng_
  const std::int64_t a = spec_.action_dim;
  policy_ = nn::GaussianPolicy(layout_, a, squashed_);
  const bool norm = settings_.critic_layer_norm;
  q1_ = nn::QNetwork(layout_, a, false, norm);
  q2_ = nn::QNetwork(layout_, a, false, norm);
  v_ = nn::VNetwork(layout_, norm);
  v_target_ = nn::VNetwork(layout_, norm);
  for (torch::nn::Module* m : std::initializer_list<torch::nn::Module*>{policy_.get(), q1_.get(), q2_.get(),
                                                                        v_.get(), v_target_.get()}) {
    m->to(device_);
    nn::set_encoder_precision(*m, precision);
  }
  nn::polyak_update(*v_target_, *v_, 1.0);
  for (auto& p : v_target_->parameters()) p.set_requires_grad(false);

  const double lr = settings_.lr, beta1 = settings_.beta1;
  policy_opt_ = make_adam(policy_->parameters(), lr, beta1, "actor_critic's policy network");
  auto q_params = q1_->parameters();
  for (auto& p : q2_->parameters()) q_params.push_back(p);
  q_opt_ = make_adam(q_params, lr, beta1,
                     "actor_critic's Q networks");  // Adam is per parameter: one optimiser = two
  v_opt_ = make_adam(v_->parameters(), lr, beta1, "actor_critic's V network");
}

void ActorCritic::allocate_batches() {
  const std::int64_t a = spec_.action_dim;
  replay_ = std::make_unique<ReplayBuffer>(spec_, settings_.replay_capacity, settings_.frame_channels,
                                           cache_prior_);
  batch_ = replay_->make_batch(batch_size_);
  if (!batch_.prior_mean.defined() && prior_) {
    batch_.prior_mean = torch::empty({batch_size_, a});
    batch_.prior_std = torch::empty({batch_size_, a});
    prior_obs_.resize(static_cast<std::size_t>(batch_size_) * spec_.obs_bytes());
  }
  device_batch_ = batch_;
  if (!device_.is_cpu()) {
    auto to = [&](const torch::Tensor& t) { return t.defined() ? t.to(device_) : t; };
    device_batch_.obs = to(batch_.obs);
    device_batch_.next_obs = to(batch_.next_obs);
    device_batch_.action = to(batch_.action);
    device_batch_.reward = to(batch_.reward);
    device_batch_.terminated = to(batch_.terminated);
    device_batch_.prior_mean = to(batch_.prior_mean);
    device_batch_.prior_std = to(batch_.prior_std);
  }
  noise_cpu_ = torch::empty({batch_size_, a});
  noise_ = device_.is_cpu() ? noise_cpu_ : noise_cpu_.to(device_);
  prior_mean_.resize(a);
  prior_std_.resize(a);
  if (demo_rows_ > 0) load_demonstrations();
}

void ActorCritic::load_demonstrations() {
  DemoReader reader(context_.demonstrations);
  const DemoFileInfo& info = reader.info();
  if (info.obs_shape != spec_.obs_shape || info.obs_dtype != spec_.obs_dtype ||
      info.action_dim() != spec_.action_dim)
    throw std::runtime_error(context_.demonstrations +
                             ": its observations or actions are not this environment's (" + spec_.name + ")");
  // The capacity from the headers; then one episode's frames in memory at a time (the
  // roundabout's 40 are about 1 GB of frames).
  long steps = 0;
  for (int i = 0; i < info.episodes; ++i) steps += reader.episode_header(i).length;
  if (steps == 0) throw std::runtime_error(context_.demonstrations + ": no demonstrated steps");
  demo_replay_ = std::make_unique<ReplayBuffer>(spec_, steps, settings_.frame_channels, cache_prior_);
  const std::size_t bytes = spec_.obs_bytes();
  std::vector<float> action(static_cast<std::size_t>(spec_.action_dim));
  int recomputed = 0;
  for (int i = 0; i < info.episodes; ++i) {
    const DemoEpisode e = reader.episode(i);
    recomputed += e.rewards_recomputed;
    for (long t = 0; t < e.length; ++t) {
      const bool done = e.dones[t] != 0, last = t + 1 == e.length;
      // A last step that is no terminal (a timeout) has no next observation in the file.
      if (last && !done) break;
      for (int d = 0; d < spec_.action_dim; ++d)
        action[d] =
            normalise_action(e.actions[t * spec_.action_dim + d], info.action_low[d], info.action_high[d]);
      Transition tr;
      tr.obs = &e.obs[t * bytes];
      tr.next_obs = last ? tr.obs : &e.obs[(t + 1) * bytes];  // a terminal's is never read
      tr.action = action.data();
      tr.reward = e.rewards[t];
      tr.terminated = done;
      tr.episode_start = t == 0;
      if (cache_prior_) {
        prior_->query(tr.obs, 1, prior_mean_.data(), prior_std_.data());
        demo_replay_->add(tr, prior_mean_.data(), prior_std_.data());
      } else {
        demo_replay_->add(tr);
      }
    }
  }
  if (recomputed > 0)
    context_.warn("actor_critic",
                  context_.demonstrations + ": " + std::to_string(recomputed) +
                      " demonstration(s) without recorded rewards (format 1): the sparse reward of "
                      "each one's success is used (docs/demonstrators.md)");
}

std::vector<torch::Tensor> ActorCritic::all_parameters() const {
  std::vector<torch::Tensor> out;
  for (const torch::nn::Module* m : std::initializer_list<const torch::nn::Module*>{
           policy_.get(), q1_.get(), q2_.get(), v_.get(), v_target_.get()})
    for (const auto& p : m->parameters()) out.push_back(p.detach().cpu());
  return out;
}

ActorCritic::Sample ActorCritic::sample_policy(const torch::Tensor& obs) {
  return sample_from(policy_->forward(obs), obs.size(0));
}

ActorCritic::Sample ActorCritic::sample_from(nn::GaussianOut dist, std::int64_t n) {
  Sample s;
  s.dist = std::move(dist);
  torch::Tensor noise;
  if (n == batch_size_) {
    rng_.normal_(noise_cpu_);
    if (!device_.is_cpu()) noise_.copy_(noise_cpu_);
    noise = noise_;
  } else {
    torch::Tensor cpu = torch::empty({n, spec_.action_dim});
    rng_.normal_(cpu);
    noise = cpu.to(device_);
  }
  s.u = s.dist.mean + s.dist.std * noise;
  if (squashed_) {
    s.action = torch::tanh(s.u);
    s.log_prob = nn::tanh_log_prob(s.u, s.dist.mean, s.dist.std);
  } else {
    s.action = s.u;
    s.log_prob = nn::gaussian_log_prob(s.u, s.dist.mean, s.dist.std);
  }
  return s;
}

void ActorCritic::act(const void* obs, ActMode mode, float* action) {
  const int a = spec_.action_dim;
  if (mode == ActMode::explore && transitions_ < warmup_) {
    std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
    for (int i = 0; i < a; ++i) action[i] = uniform(rng_.std_rng);
    return;
  }
  torch::NoGradGuard no_grad;
  auto x = nn::observations_to_tensor(layout_, obs, 1).to(device_);
  torch::Tensor out;
  if (mode == ActMode::deterministic) {
    auto dist = policy_->forward(x);
    out = squashed_ ? torch::tanh(dist.mean) : dist.mean;
  } else {
    out = sample_policy(x).action;
  }
  if (imitation_) {
    choose_with_imitation(obs, x, out, action);
    return;
  }
  out = out.to(torch::kCPU).contiguous();
  std::copy(out.data_ptr<float>(), out.data_ptr<float>() + a, action);
}

void ActorCritic::choose_with_imitation(const void* obs, const torch::Tensor& x,
                                        const torch::Tensor& policy_action, float* action) {
  const int a = spec_.action_dim;
  acted_mean_.resize(a);
  acted_std_.resize(a);
  prior_->query(obs, 1, acted_mean_.data(), acted_std_.data());
  const auto* bytes = static_cast<const unsigned char*>(obs);
  acted_obs_.assign(bytes, bytes + spec_.obs_bytes());
  // The prior's mean as an action, as BC acts with it: clipped to the action box.
  torch::Tensor imitation = torch::from_blob(acted_mean_.data(), {1, a}).clamp(-1.0, 1.0).to(device_);
  auto both = torch::cat({policy_action.to(imitation.dtype()), imitation});  // (2, A)
  auto q_of = [&](nn::QNetwork& q) {
    auto f = q->encode(x);
    return q->head(f.expand({2, f.size(1)}), both);
  };
  auto q = torch::min(q_of(q1_), q_of(q2_)).to(torch::kCPU);
  const int pick = better_proposal(q[0].item<double>(), q[1].item<double>());
  ++acts_;
  imitation_acts_ += pick;
  auto chosen = both[pick].to(torch::kCPU).contiguous();
  std::copy(chosen.data_ptr<float>(), chosen.data_ptr<float>() + a, action);
}

Metrics ActorCritic::observe(const Transition& t) {
  if (cache_prior_) {
    // IBRL's act() asked the prior about this observation already: the same answer.
    const bool asked = !acted_obs_.empty() && std::memcmp(acted_obs_.data(), t.obs, acted_obs_.size()) == 0;
    if (asked) {
      replay_->add(t, acted_mean_.data(), acted_std_.data());
    } else {
      prior_clock_.time([&] { prior_->query(t.obs, 1, prior_mean_.data(), prior_std_.data()); });
      replay_->add(t, prior_mean_.data(), prior_std_.data());
    }
  } else {
    replay_->add(t);
  }
  ++transitions_;
  if (transitions_ < warmup_ || replay_->size() < 1 || (transitions_ - warmup_) % update_every_ != 0)
    return {};
  return update_clock_.time([&] {
    Metrics m;
    for (long i = 0; i < settings_.updates_per_step; ++i) m = update();
    return m;
  });
}

std::map<std::string, double> ActorCritic::profile() const {
  return {{"update_s", update_clock_.seconds() - prior_in_updates_s_}, {"prior_s", prior_clock_.seconds()}};
}

void ActorCritic::reset_profile() {
  update_clock_.reset();
  prior_clock_.reset();
  prior_in_updates_s_ = 0;
}

Metrics ActorCritic::update() {
  if (demo_replay_) {
    // RLPD's symmetric sampling: the online rows first, then the demonstrations'.
    replay_->sample_rows(rng_.std_rng, batch_, 0, batch_size_ - demo_rows_);
    demo_replay_->sample_rows(rng_.std_rng, batch_, batch_size_ - demo_rows_, demo_rows_);
  } else {
    replay_->sample(rng_.std_rng, batch_);
  }
  if (prior_ && !cache_prior_) {
    // As the reference code does it: the prior on every batch (same answer, more work).
    const double before = prior_clock_.seconds();
    prior_clock_.time([&] {
      const std::size_t bytes = spec_.obs_bytes();
      for (int j = 0; j < batch_size_; ++j)
        replay_->observation(batch_.index[j], false, &prior_obs_[j * bytes]);
      prior_->query(prior_obs_.data(), batch_size_, batch_.prior_mean.data_ptr<float>(),
                    batch_.prior_std.data_ptr<float>());
    });
    prior_in_updates_s_ += prior_clock_.seconds() - before;
  }
  ReplayBatch& b = device_batch_;
  if (!device_.is_cpu()) {
    b.obs.copy_(batch_.obs);
    b.next_obs.copy_(batch_.next_obs);
    b.action.copy_(batch_.action);
    b.reward.copy_(batch_.reward);
    b.terminated.copy_(batch_.terminated);
    if (b.prior_mean.defined()) {
      b.prior_mean.copy_(batch_.prior_mean);
      b.prior_std.copy_(batch_.prior_std);
    }
  }

  return sac_update(b);
}

template <class First, class Second>
void ActorCritic::run_pair(First&& first, Second&& second) {
  if (side_by_side_) {
    nn::run_side_by_side(first, second);
  } else {
    first();
    second();
  }
}

void ActorCritic::backward_losses(const ActorCriticLosses& l) {
  clear_grads(*policy_opt_);
  l.actor_loss.backward();
  clear_grads(*q_opt_);  // drops what the actor's backward left in the Q heads
  clear_grads(*v_opt_);
  (l.q_loss + l.v_loss).backward();
}

Metrics ActorCritic::finish_update(const RegulariserTerms& terms, const ActorCriticLosses& l,
                                   const torch::Tensor& q1_data, const torch::Tensor& q2_data,
                                   const Sample& pi) {
  nn::polyak_update(*v_target_, *v_, tau_);
  Metrics m = regulariser_->update(terms);
  ++updates_;
  m["q_loss"] = l.q_loss.item<double>();
  m["v_loss"] = l.v_loss.item<double>();
  m["actor_loss"] = l.actor_loss.item<double>();
  m["q_mean"] = torch::min(q1_data, q2_data).mean().item<double>();
  m["policy_std"] = pi.dist.std.mean().item<double>();
  m["updates"] = static_cast<double>(updates_);
  if (imitation_) {
    // How often the imitation actor won since the last update, acting (explore or test), and in
    // this batch's V targets.
    if (acts_ > 0)
      m["imitation_action_share"] = static_cast<double>(imitation_acts_) / static_cast<double>(acts_);
    acts_ = imitation_acts_ = 0;
  }
  if (demo_replay_) m["demo_rows"] = static_cast<double>(demo_rows_);
  return m;
}

// One update, as the header writes it, in three phases: the five encoder passes with their heads;
// the losses and the heads' backward; the four encoder backward passes and the three Adam steps.
// The first and last phases are two independent lists of work, which run_pair runs one after the
// other, or side by side on two threads (side_by_side_: this thread the policy, its sample, Q1
// and the target V on the first half of s'; the helper Q2, V and the target V on the rest).
// On two threads the encoders' features enter the heads as leaves, so the heads' backward stops
// at them and each encoder's backward runs from its leaf's gradient on its own thread; that is
// exactly the gradient one autograd pass brings to those features (every feature tensor has one
// consumer that is not detached), and on one thread the features are the encoders' own outputs
// and one pass goes through all (fewer autograd calls): one and two threads learn the same bits
// (a test compares them). The target V's
// encoder, which has no backward pass, is split by image only on two threads and only where each
// image's features are those of the whole batch (oneDNN's AVX-512 kernels; the test checks it);
// splitting a network with a weight gradient would split that gradient's sum over the batch. Its
// head runs on the whole batch after the phase: OpenBLAS's Linear on half a batch does not give
// the same bits.
Metrics ActorCritic::sac_update(ReplayBatch& b) {
  auto leaf = [this](const torch::Tensor& f) { return side_by_side_ ? f.detach().requires_grad_(true) : f; };
  torch::Tensor v_next, f_pi, f1, f2, f_v, l_pi, l1, l2, l_v, q1_data, q2_data, q1_pi, q2_pi, v;
  Sample pi;
  const std::int64_t images = b.next_obs.size(0);
  const std::int64_t half = side_by_side_ && nn::rows_independent_of_batch() ? images / 2 : 0;
  torch::Tensor v_next_first;
  {
    // The policy, Q1, Q2 and V all read s: one first-layer im2col per thread serves them (on one
    // thread this outer scope keeps it across both lists). Nothing writes the batch before the
    // next update's gather.
    std::optional<nn::SharedFirstLayer> across_both;
    if (!side_by_side_) across_both.emplace();
    run_pair(
        [&] {
          {
            nn::SharedFirstLayer shared;
            f_pi = policy_->encode(b.obs);
            l_pi = leaf(f_pi);
            pi = sample_from(policy_->head(l_pi), b.obs.size(0));  // the update's only random draw
            f1 = q1_->encode(b.obs);
            l1 = leaf(f1);
            q1_data = q1_->head(l1, b.action);
            // The actor's gradient needs d Q / d a~ only: the features are constants for it.
            q1_pi = shared_encoder_ ? q1_->head(l1.detach(), pi.action) : q1_->forward(b.obs, pi.action);
          }
          if (half > 0) {
            torch::NoGradGuard no_grad;
            v_next_first = v_target_->encode(b.next_obs.narrow(0, 0, half));
          }
        },
        [&] {
          {
            nn::SharedFirstLayer shared;
            f2 = q2_->encode(b.obs);
            l2 = leaf(f2);
            q2_data = q2_->head(l2, b.action);
            f_v = v_->encode(b.obs);
            l_v = leaf(f_v);
            v = v_->head(l_v);
          }
          torch::NoGradGuard no_grad;
          v_next = v_target_->encode(b.next_obs.narrow(0, half, images - half));
        });
  }
  {
    torch::NoGradGuard no_grad;
    v_next = v_target_->head(half > 0 ? torch::cat({v_next_first, v_next}) : v_next);
  }
  q2_pi = shared_encoder_ ? q2_->head(l2.detach(), pi.action) : q2_->forward(b.obs, pi.action);
  PolicyBatch pb{pi.dist.mean, pi.dist.std, pi.log_prob, b.prior_mean, b.prior_std};
  RegulariserTerms terms = regulariser_->terms(pb);
  torch::Tensor imitation_q;  // IBRL: min_i Q_i(s, mu_E(s)), a target only
  if (imitation_) {
    torch::NoGradGuard no_grad;
    const auto mu = b.prior_mean.clamp(-1.0, 1.0);
    imitation_q = shared_encoder_ ? torch::min(q1_->head(l1.detach(), mu), q2_->head(l2.detach(), mu))
                                  : torch::min(q1_->forward(b.obs, mu), q2_->forward(b.obs, mu));
  }
  ActorCriticLosses l = actor_critic_losses(q1_data, q2_data, q1_pi, q2_pi, v, v_next, b.reward, b.terminated,
                                            terms, gamma_, imitation_q);

  backward_losses(l);  // on two threads down to the features' leaves, on one through the encoders
  auto encoder_backward = [](const torch::Tensor& features, const torch::Tensor& leaf_of_it) {
    torch::autograd::backward({features}, {leaf_of_it.grad()});
  };
  if (side_by_side_)
    nn::run_side_by_side(
        [&] {
          encoder_backward(f_pi, l_pi);
          encoder_backward(f1, l1);
        },
        [&] {
          encoder_backward(f2, l2);
          encoder_backward(f_v, l_v);
        });
  run_pair(
      [&] {
        policy_opt_->step();
        v_opt_->step();
      },
      [&] { q_opt_->step(); });
  Metrics m = finish_update(terms, l, q1_data, q2_data, pi);
  if (imitation_)
    m["imitation_bootstrap_share"] = (imitation_q > torch::min(q1_pi, q2_pi).detach() - terms.value)
                                         .to(torch::kFloat)
                                         .mean()
                                         .item<double>();
  return m;
}

NamedState ActorCritic::named_state() const {
  return {{{"policy", policy_.ptr().get()},
           {"q1", q1_.ptr().get()},
           {"q2", q2_.ptr().get()},
           {"v", v_.ptr().get()},
           {"v_target", v_target_.ptr().get()}},
          {{"policy_adam", policy_opt_.get()}, {"q_adam", q_opt_.get()}, {"v_adam", v_opt_.get()}}};
}

void ActorCritic::save(const std::string& dir) const {
  fs::create_directories(fs::path(dir) / "regulariser");
  torch::serialize::OutputArchive archive;
  named_state().save(archive);
  rng_.save_torch(archive);
  priorlab::nn::save_archive_file(archive, (fs::path(dir) / "networks.pt").string());
  regulariser_->save((fs::path(dir) / "regulariser").string());
  replay_->save((fs::path(dir) / "replay.bin").string());
  write_json((fs::path(dir) / "actor_critic.json").string(), {{"transitions", transitions_},
                                                              {"updates", updates_},
                                                              {"std_rng", rng_.save_std()},
                                                              {"config", config_}});
}

// IBRL acts with its critics too (the better proposal by Q): they go into policy.pt beside the
// policy, so that the kept best policy tests as it acted.
void ActorCritic::save_policy(const std::string& dir) const {
  if (!imitation_) {
    save_policy_file(dir, *policy_);
    return;
  }
  fs::create_directories(dir);
  torch::serialize::OutputArchive archive;
  save_module(archive, "policy", *policy_);
  save_module(archive, "q1", *q1_);
  save_module(archive, "q2", *q2_);
  priorlab::nn::save_archive_file(archive, (fs::path(dir) / "policy.pt").string());
}

void ActorCritic::load_policy(const std::string& dir) {
  if (!imitation_) {
    load_policy_file(dir, *policy_, device_);
    return;
  }
  torch::serialize::InputArchive archive;
  archive.load_from((fs::path(dir) / "policy.pt").string(), device_);
  load_module(archive, "policy", *policy_);
  load_module(archive, "q1", *q1_);
  load_module(archive, "q2", *q2_);
}

void ActorCritic::load(const std::string& dir) {
  nlohmann::json state = read_json((fs::path(dir) / "actor_critic.json").string());
  torch::serialize::InputArchive archive;
  archive.load_from((fs::path(dir) / "networks.pt").string(), device_);
  named_state().load(archive);
  rng_.load_torch(archive);
  regulariser_->load((fs::path(dir) / "regulariser").string());
  replay_->load((fs::path(dir) / "replay.bin").string());
  transitions_ = state.at("transitions").get<long>();
  updates_ = state.at("updates").get<long>();
  rng_.load_std(state.at("std_rng"));
}

}  // namespace priorlab::agents
