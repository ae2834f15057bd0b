// The agents on pendulum with tiny settings: the tanh log-prob correction through the sampling
// path, deterministic evaluation, exact resume (N steps straight = N/2 + save + load into a fresh
// agent + N/2), determinism, cached prior answers, and loading through the host.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "actor_critic.h"
#include "configured.h"
#include "gail.h"
#include "host_fixture.h"
#include "pendulum.h"
#include "ppo.h"
#include "priorlab/demo_file.h"
#include "priorlab/demonstrator.h"
#include "priorlab/episode.h"
#include "priorlab/torch/demo_dataset.h"
#include "priorlab/torch/fused_adam.h"
#include "priorlab/torch/gaussian.h"
#include "priorlab/torch/networks.h"
#include "priorlab/torch/threads.h"
#include "regularisers.h"
#include "stand_in_prior.h"

using namespace priorlab;
using namespace priorlab::agents;
using priorlab::classic::Pendulum;

namespace {

nlohmann::json pendulum_config() { return {{"g", 10.0}, {"max_episode_steps", 50}}; }

struct World {
  Pendulum env{pendulum_config()};
  Context ctx;
  std::shared_ptr<testkit::StandInPrior> prior;
  explicit World(std::uint64_t seed) {
    nn::configure_threads(1);
    ctx.seed = seed;
    ctx.env_spec = &env.spec();
    prior = std::make_shared<testkit::StandInPrior>(env.spec().obs_bytes(), false, env.spec().action_dim);
    ctx.prior = prior;
  }
};

nlohmann::json small_ac() {
  return testkit::configured<ActorCritic>({{"warmup_steps", 30},
                                           {"batch_size", 8},
                                           {"replay_capacity", 120},
                                           {"gamma", 0.99},
                                           {"tau", 0.005},
                                           {"lr", 3e-4},
                                           {"beta1", 0.5},
                                           {"update_every", 1},
                                           {"frame_channels", 3},
                                           {"shared_encoder", true},
                                           {"cache_prior", true}});
}
nlohmann::json small_ppo() {
  return testkit::configured<Ppo>({{"horizon", 64}, {"minibatch", 16}, {"epochs", 2}});
}
// GAIL with that generator and a small discriminator schedule.
nlohmann::json small_gail() {
  return testkit::configured<Gail>({{"generator", small_ppo()}, {"disc_minibatches", 4}, {"disc_batch", 16}});
}

std::shared_ptr<Regulariser> make_regulariser(const std::string& name, const Context& ctx) {
  using namespace regularisers;
  if (name == "value_penalty")
    return std::make_shared<ValuePenalty>(testkit::configured<ValuePenalty>(), ctx);
  if (name == "policy_constraint")
    return std::make_shared<PolicyConstraint>(testkit::configured<PolicyConstraint>(), ctx);
  return std::make_shared<Entropy>(testkit::configured<Entropy>(), ctx);
}

// Episodes [from, from + count) of the host's loop (episode seeds from the index); returns the
// actions taken.
std::vector<float> run_episodes(Agent& agent, long from, long count) {
  Pendulum env(pendulum_config());
  struct Actions : EpisodeObserver {
    std::vector<float> taken;
    void on_step(const Environment&, const StepView& step) override { taken.push_back(step.action[0]); }
  } actions;
  EpisodeDriver driver(env);
  AgentPolicy explore(agent, ActMode::explore);
  AgentFeed feed(agent);
  for (long e = from; e < from + count; ++e)
    driver.run(explore, {static_cast<std::uint64_t>(1000 + e), Split::train, -1}, {&feed, &actions});
  return actions.taken;
}

std::size_t first_difference(const std::vector<float>& a, const std::vector<float>& b) {
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  return i;
}

void expect_same_parameters(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(torch::equal(a[i], b[i])) << "parameter " << i;
}

std::string write_demos(const std::filesystem::path& dir) {
  Pendulum env(pendulum_config());
  std::string file = (dir / "demos.h5").string();
  DemoWriter writer(file, env.spec(), "test", "energy");
  for (int e = 0; e < 3; ++e) {
    DemoEpisode ep;
    ep.scenario = "pendulum";
    ep.style = "energy";
    ep.success = true;
    float obs[3];
    env.reset({static_cast<std::uint64_t>(e), Split::train, -1}, obs);
    for (int t = 0; t < 50; ++t) {
      float a = std::clamp(obs[2] * obs[0], -1.0f, 1.0f);  // pump energy
      ep.obs.insert(ep.obs.end(), reinterpret_cast<unsigned char*>(obs),
                    reinterpret_cast<unsigned char*>(obs) + 12);
      ep.actions.push_back(a);
      env.step(&a, obs);
    }
    ep.length = 50;
    writer.add(ep);
  }
  return file;
}

}  // namespace

TEST(ActorCritic, TanhLogProbCorrectionOnTheSamplingPath) {
  World w(1);
  ActorCritic sac(small_ac(), w.ctx, make_regulariser("entropy", w.ctx));
  ASSERT_TRUE(sac.squashed());
  torch::NoGradGuard no_grad;
  auto obs = torch::tensor({{1.0f, 0.0f, 0.5f}, {0.0f, 1.0f, -2.0f}, {-1.0f, 0.0f, 4.0f}});
  auto s = sac.sample_policy(obs);
  for (int j = 0; j < 3; ++j) {
    double u = s.u[j][0].item<double>(), m = s.dist.mean[j][0].item<double>(),
           sd = s.dist.std[j][0].item<double>();
    double z = (u - m) / sd;
    double by_hand = -0.5 * z * z - std::log(sd) - 0.5 * std::log(2 * M_PI) -
                     std::log(1 - std::tanh(u) * std::tanh(u) + 1e-6);
    EXPECT_NEAR(s.log_prob[j].item<double>(), by_hand, 1e-4);
    EXPECT_NEAR(s.action[j][0].item<double>(), std::tanh(u), 1e-6);
  }
  ActorCritic vp(small_ac(), w.ctx, make_regulariser("value_penalty", w.ctx));
  ASSERT_FALSE(vp.squashed());
  auto p = vp.sample_policy(obs);
  EXPECT_TRUE(torch::allclose(p.action, p.u));
  EXPECT_TRUE(torch::allclose(p.log_prob, nn::gaussian_log_prob(p.u, p.dist.mean, p.dist.std)));
}

TEST(ActorCritic, DeterministicActionIsTheMeanSquashedForSac) {
  World w(2);
  for (const char* reg : {"entropy", "value_penalty"}) {
    ActorCritic agent(small_ac(), w.ctx, make_regulariser(reg, w.ctx));
    float obs[3] = {0.6f, 0.8f, -1.0f}, a[1], b[1];
    agent.act(obs, ActMode::deterministic, a);
    agent.act(obs, ActMode::deterministic, b);
    EXPECT_EQ(a[0], b[0]);
    torch::NoGradGuard no_grad;
    auto mean = agent.policy()->forward(torch::tensor({{0.6f, 0.8f, -1.0f}})).mean[0][0].item<float>();
    EXPECT_NEAR(a[0], agent.squashed() ? std::tanh(mean) : mean, 1e-6) << reg;
  }
}

// bf16 is the image encoders' option: a vector observation's agent refuses it in one line.
TEST(ActorCritic, Bf16EncodersAreRefusedWhereThereAreNone) {
  World w(2);
  auto config = small_ac();
  config["encoder_precision"] = "bf16";
  try {
    ActorCritic agent(config, w.ctx, make_regulariser("entropy", w.ctx));
    ADD_FAILURE() << "a pendulum agent accepted bf16 encoders";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "actor_critic: encoder_precision bf16: only image encoders have a bf16 path (these "
                 "observations are vectors)");
  }
}

class ActorCriticResume : public ::testing::TestWithParam<std::string> {};

TEST_P(ActorCriticResume, HalfSaveLoadHalfEqualsStraight) {
  const std::string reg = GetParam();
  World w(7);
  ActorCritic straight(small_ac(), w.ctx, make_regulariser(reg, w.ctx));
  auto all = run_episodes(straight, 0, 4);  // 200 steps, 170 updates, the ring wraps
  ASSERT_GT(straight.updates(), 100);

  auto dir = testkit::scratch_dir(reg);
  std::vector<float> split;
  {
    ActorCritic first(small_ac(), w.ctx, make_regulariser(reg, w.ctx));
    split = run_episodes(first, 0, 2);
    first.save(dir.string());
  }
  ActorCritic resumed(small_ac(), w.ctx, make_regulariser(reg, w.ctx));
  resumed.load(dir.string());
  auto rest = run_episodes(resumed, 2, 2);
  split.insert(split.end(), rest.begin(), rest.end());
  EXPECT_EQ(all, split);
  expect_same_parameters(straight.all_parameters(), resumed.all_parameters());
  EXPECT_EQ(straight.updates(), resumed.updates());
}

INSTANTIATE_TEST_SUITE_P(Regularisers, ActorCriticResume,
                         ::testing::Values("entropy", "value_penalty", "policy_constraint"));

TEST(ActorCritic, SameSeedSameActionsOtherSeedOther) {
  auto trace = [](std::uint64_t seed) {
    World w(seed);
    ActorCritic agent(small_ac(), w.ctx, make_regulariser("entropy", w.ctx));
    return run_episodes(agent, 0, 2);
  };
  auto a = trace(3);
  EXPECT_EQ(a, trace(3));
  EXPECT_NE(a, trace(4));
}

// With two threads the image networks' update runs its encoder passes side by side, one per
// thread (sac_update on two threads): it must learn exactly what one thread learns, bit for bit, for
// every regulariser, and stay deterministic, on every CPU class. What differs by class is how:
// on oneDNN's AVX-512 kernels the target's encoder is split by image between the threads (each
// image's features are the whole batch's: checked below); on its AVX2 kernels a half batch gives
// other last bits, so the target runs whole.
TEST(ActorCritic, TwoThreadsSideBySideLearnExactlyWhatOneThreadLearns) {
  EnvSpec spec;
  spec.name = "bird's-eye stand-in";
  spec.obs_shape = {80, 80, 9};
  spec.obs_dtype = DType::uint8;
  spec.action_dim = 2;
  const std::size_t bytes = spec.obs_bytes(), pixels = 80 * 80;
  // One episode of 44 stacked frames (3 frames of 3 channels, the newest last), each a bright
  // box moving over noise, so that the encoders see structure.
  std::mt19937 rng(11);
  const int steps = 44;
  std::vector<std::vector<unsigned char>> frames(steps + 3, std::vector<unsigned char>(pixels * 3));
  for (std::size_t f = 0; f < frames.size(); ++f)
    for (std::size_t p = 0; p < pixels; ++p)
      for (int c = 0; c < 3; ++c) {
        const bool box = (p / 80 + f) % 80 < 12 && p % 80 > 30 && p % 80 < 44;
        frames[f][p * 3 + c] = box ? 220 : static_cast<unsigned char>(rng() % 60);
      }
  auto stack = [&](int t) {
    std::vector<unsigned char> obs(bytes);
    for (std::size_t p = 0; p < pixels; ++p)
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) obs[p * 9 + k * 3 + c] = frames[t + k][p * 3 + c];
    return obs;
  };
  std::vector<float> actions(2 * steps);
  for (auto& a : actions) a = std::uniform_real_distribution<float>(-1.0f, 1.0f)(rng);
  auto train = [&](const std::string& reg, int threads, const std::string& precision = "fp32") {
    nn::configure_threads(1);
    Context ctx;
    ctx.seed = 5;
    ctx.threads = threads;
    ctx.env_spec = &spec;
    ctx.prior = std::make_shared<testkit::StandInPrior>(bytes, true, 2);
    auto config = small_ac();
    config["warmup_steps"] = 36;
    config["batch_size"] = 4;
    config["encoder_precision"] = precision;
    ActorCritic agent(config, ctx, make_regulariser(reg, ctx));
    std::vector<double> losses;
    for (int t = 0; t < steps; ++t) {
      auto obs = stack(t), next = stack(t + 1);
      Transition tr;
      tr.obs = obs.data();
      tr.next_obs = next.data();
      tr.action = &actions[2 * t];
      tr.reward = t % 7 == 0 ? 1.0 : 0.0;
      tr.episode_start = t == 0;
      for (const auto& [k, v] : agent.observe(tr))
        if (k.find("loss") != std::string::npos) losses.push_back(v);
    }
    EXPECT_EQ(agent.updates(), steps - 36 + 1);
    return std::make_pair(agent.all_parameters(), losses);
  };
  // Where the update splits the target's encoder, a half batch gives each image the bits the
  // whole batch gives it.
  {
    nn::configure_threads(1);
    torch::manual_seed(3);
    nn::ObsLayout layout;
    layout.shape = {80, 80, 9};
    layout.image = true;
    nn::Encoder encoder(layout);
    std::vector<unsigned char> batch;
    for (int t = 0; t < 32; ++t) {
      auto obs = stack(t % steps);
      batch.insert(batch.end(), obs.begin(), obs.end());
    }
    torch::NoGradGuard no_grad;
    // The replay's layout: uint8 NCHW.
    const torch::Tensor x =
        torch::from_blob(batch.data(), {32, 80, 80, 9}, torch::kUInt8).permute({0, 3, 1, 2}).contiguous();
    const torch::Tensor whole = encoder->forward(x);
    const torch::Tensor halves =
        torch::cat({encoder->forward(x.narrow(0, 0, 16)), encoder->forward(x.narrow(0, 16, 16))});
    if (nn::rows_independent_of_batch()) {
      EXPECT_TRUE(torch::equal(whole, halves))
          << "the target's encoder would be split where a half batch differs";
    } else {
      std::printf(
          "[ info ] oneDNN's kernels here are not AVX-512: the target's encoder runs whole (half batches "
          "%s)\n",
          torch::equal(whole, halves) ? "agreed on this batch" : "differ in the last bits");
    }
  }
  for (const std::string reg : {"entropy", "value_penalty", "policy_constraint"}) {
    SCOPED_TRACE(reg);
    auto one = train(reg, 1), two = train(reg, 2), again = train(reg, 2);
    ASSERT_FALSE(one.second.empty());
    EXPECT_EQ(one.second, two.second);
    EXPECT_EQ(two.second, again.second);
    expect_same_parameters(one.first, two.first);
  }
  // bf16 encoders (opt-in): their own bits, the same on one thread and two; not fp32's.
  if (nn::bf16_supported()) {
    auto fp32 = train("value_penalty", 1), one = train("value_penalty", 1, "bf16"),
         two = train("value_penalty", 2, "bf16");
    EXPECT_EQ(one.second, two.second);
    expect_same_parameters(one.first, two.first);
    ASSERT_EQ(one.second.size(), fp32.second.size());
    EXPECT_NE(one.second, fp32.second);
    for (std::size_t i = 0; i < one.second.size(); ++i) EXPECT_TRUE(std::isfinite(one.second[i])) << i;
  }
}

TEST(ActorCritic, PriorIsQueriedOncePerStoredTransition) {
  World w(5);
  ActorCritic agent(small_ac(), w.ctx, make_regulariser("value_penalty", w.ctx));
  run_episodes(agent, 0, 2);  // 100 transitions, 71 updates of batch 8
  EXPECT_EQ(w.prior->queries, 100);
  // Uncached (as the reference code does it) gives the very same learning, at more queries.
  World w2(5);
  auto config = small_ac();
  config["cache_prior"] = false;
  config["shared_encoder"] = false;
  ActorCritic plain(config, w2.ctx, make_regulariser("value_penalty", w2.ctx));
  run_episodes(plain, 0, 2);
  EXPECT_EQ(w2.prior->queries, 71 * 8);
  auto a = agent.all_parameters(), b = plain.all_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::allclose(a[i], b[i], 1e-4, 1e-5)) << i;
}

// RLPD's batches (docs/agents.md): of a batch of 8 at demo_ratio 0.5, the last 4 rows are
// demonstrated transitions and the first 4 online ones, counted by their observations; the
// demonstrations' replay holds every step (a format 1 file's rewards recomputed: +1 and terminal
// on each success's last step); its critics have their LayerNorms; updates_per_step multiplies
// the updates.
TEST(Rlpd, EveryBatchIsHalfDemonstrationsAndItsCriticsAreLayerNormed) {
  auto dir = testkit::scratch_dir("rlpd");
  World w(4);
  w.ctx.demonstrations = write_demos(dir);
  w.ctx.prior = nullptr;
  auto config = small_ac();
  config["demo_ratio"] = 0.5;
  config["critic_layer_norm"] = true;
  ActorCritic agent(config, w.ctx, make_regulariser("entropy", w.ctx));
  ASSERT_NE(agent.demo_replay(), nullptr);
  EXPECT_EQ(agent.demo_replay()->size(), 150);
  int terminals = 0;
  for (long i = 0; i < 150; ++i) terminals += agent.demo_replay()->terminated(i);
  EXPECT_EQ(terminals, 3);
  EXPECT_EQ(agent.demo_replay()->reward(49), 1.0f);
  EXPECT_EQ(agent.demo_replay()->reward(48), 0.0f);
  std::set<std::vector<float>> demonstrated;
  {
    DemoReader reader(w.ctx.demonstrations);
    for (int e = 0; e < 3; ++e) {
      const DemoEpisode ep = reader.episode(e);
      const auto* f = reinterpret_cast<const float*>(ep.obs.data());
      for (long t = 0; t < ep.length; ++t) demonstrated.insert(std::vector<float>(f + 3 * t, f + 3 * t + 3));
    }
  }
  run_episodes(agent, 0, 1);  // 50 steps: 21 updates
  EXPECT_EQ(agent.updates(), 21);
  const ReplayBatch& b = agent.last_batch();
  const float* obs = b.obs.data_ptr<float>();
  for (int row = 0; row < 8; ++row)
    EXPECT_EQ(demonstrated.count(std::vector<float>(obs + 3 * row, obs + 3 * row + 3)), row >= 4 ? 1u : 0u)
        << "row " << row;
  int norms = 0;
  for (const auto& p : agent.q1()->named_parameters()) norms += p.key().find("_norm") != std::string::npos;
  EXPECT_EQ(norms, 6);  // three LayerNorms, each a scale and a shift
  World plain_world(4);
  ActorCritic plain(small_ac(), plain_world.ctx, make_regulariser("entropy", plain_world.ctx));
  for (const auto& p : plain.q1()->named_parameters()) EXPECT_EQ(p.key().find("_norm"), std::string::npos);
  // The update-to-data ratio.
  World w3(4);
  w3.ctx.demonstrations = w.ctx.demonstrations;
  w3.ctx.prior = nullptr;
  config["updates_per_step"] = 3;
  ActorCritic utd(config, w3.ctx, make_regulariser("entropy", w3.ctx));
  run_episodes(utd, 0, 1);
  EXPECT_EQ(utd.updates(), 63);
  Context no_demos = w.ctx;
  no_demos.demonstrations.clear();
  EXPECT_THROW(ActorCritic(config, no_demos, make_regulariser("entropy", no_demos)), std::runtime_error);
}

Metrics drive_pendulum_until(Agent& agent, const std::string& key);  // below, with the GAIL tests

namespace {
// Sets both critics of `agent` by hand to Q(s, a) = sign * a_0 + 1 for |a_0| <= 1: every weight
// zero but the path from the action's first component through one unit of each layer.
void set_critics_by_hand(ActorCritic& agent, float sign) {
  torch::NoGradGuard no_grad;
  for (nn::QNetwork* q : {&agent.q1(), &agent.q2()}) {
    for (auto& p : (*q)->parameters()) p.zero_();
    auto named = (*q)->named_parameters();
    named["action.weight"][0][0] = sign;
    named["action.bias"][0] = 1.0f;
    named["fc1.weight"][0][nn::EncoderImpl::kFeatures] = 1.0f;
    named["fc2.weight"][0][0] = 1.0f;
    named["out.weight"][0][0] = 1.0f;
  }
}
}  // namespace

// IBRL: acting takes whichever of the policy's action and the prior's mean (clipped) the critics
// value more, with critics set by hand so that the right answer is known; the prior's answer for
// the observation acted on is the one observe() stores (one query); the V target is the better of
// the policy's soft value and the imitation actor's Q, against hand-computed values.
TEST(Ibrl, ActsAndBootstrapsWithTheBetterOfThePolicyAndThePriorsMean) {
  World w(6);
  auto config = small_ac();
  config["imitation_actor"] = "prior_mean";
  ActorCritic agent(config, w.ctx, make_regulariser("entropy", w.ctx));
  const float obs[3] = {1.0f, 0.0f, 0.0f};  // the stand-in prior's mean: 0.5 tanh(1)
  const float imitation = static_cast<float>(0.5 * std::tanh(1.0));
  float policy_action = 0;
  {
    torch::NoGradGuard no_grad;
    policy_action =
        torch::tanh(agent.policy()->forward(torch::from_blob(const_cast<float*>(obs), {1, 3})).mean)
            .item<float>();
  }
  ASSERT_NE(policy_action, imitation);
  for (float sign : {1.0f, -1.0f}) {
    set_critics_by_hand(agent, sign);
    float action = 0;
    agent.act(obs, ActMode::deterministic, &action);
    const float q_policy = sign * policy_action + 1, q_imitation = sign * imitation + 1;
    EXPECT_FLOAT_EQ(action, q_imitation > q_policy ? imitation : policy_action) << "sign " << sign;
  }
  EXPECT_EQ(better_proposal(1.0, 2.0), 1);
  EXPECT_EQ(better_proposal(2.0, 1.0), 0);
  EXPECT_EQ(better_proposal(1.0, 1.0), 0);
  // observe() of the observation just acted on stores the prior's answer from act().
  const long before = w.prior->queries;
  float action = 0;
  const float fresh[3] = {0.2f, 0.3f, 0.4f}, next[3] = {0.9f, 0.1f, 0.0f};
  agent.act(fresh, ActMode::deterministic, &action);
  EXPECT_EQ(w.prior->queries, before + 1);
  agent.observe(Transition{fresh, &action, -1.0, next, false, false, true});
  EXPECT_EQ(w.prior->queries, before + 1);
  agent.observe(Transition{next, &action, -1.0, fresh, false, false, false});  // not acted on
  EXPECT_EQ(w.prior->queries, before + 2);
  // The V target: max(min Q(s, a~) - value term, min Q(s, mu_E)).
  auto t = [](std::vector<float> v) { return torch::tensor(v); };
  RegulariserTerms terms{t({0.1f, 0.1f}), t({0.0f, 0.0f}), t({0.0f, 0.0f})};
  ActorCriticLosses l = actor_critic_losses(t({0, 0}), t({0, 0}), t({1.0f, 2.0f}), t({1.5f, 1.0f}), t({0, 0}),
                                            t({0, 0}), t({0, 0}), t({0, 0}), terms, 0.99, t({2.0f, 0.5f}));
  EXPECT_FLOAT_EQ(l.v_target[0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(l.v_target[1].item<float>(), 0.9f);
  ActorCriticLosses plain = actor_critic_losses(t({0, 0}), t({0, 0}), t({1.0f, 2.0f}), t({1.5f, 1.0f}),
                                                t({0, 0}), t({0, 0}), t({0, 0}), t({0, 0}), terms, 0.99);
  EXPECT_FLOAT_EQ(plain.v_target[0].item<float>(), 0.9f);
  // Its updates report how often the imitation actor won.
  Metrics m = drive_pendulum_until(agent, "imitation_bootstrap_share");
  ASSERT_TRUE(m.count("imitation_action_share"));
  EXPECT_GE(m["imitation_bootstrap_share"], 0.0);
  EXPECT_LE(m["imitation_bootstrap_share"], 1.0);
  Context no_prior = w.ctx;
  no_prior.prior = nullptr;
  EXPECT_THROW(ActorCritic(config, no_prior, make_regulariser("entropy", no_prior)), std::runtime_error);
}

TEST(Ppo, HalfSaveLoadHalfEqualsStraightMidRollout) {
  World w(8);
  Ppo straight(small_ppo(), w.ctx);
  auto all = run_episodes(straight, 0, 4);  // 200 steps: 3 updates of 64, resumed at step 100
  EXPECT_EQ(straight.updates(), 3);
  auto dir = testkit::scratch_dir("ppo");
  std::vector<float> split;
  {
    Ppo first(small_ppo(), w.ctx);
    split = run_episodes(first, 0, 2);
    first.save(dir.string());
  }
  Ppo resumed(small_ppo(), w.ctx);
  resumed.load(dir.string());
  auto rest = run_episodes(resumed, 2, 2);
  split.insert(split.end(), rest.begin(), rest.end());
  EXPECT_EQ(all, split) << "first difference at step " << first_difference(all, split);
  expect_same_parameters(straight.all_parameters(), resumed.all_parameters());
}

// save_policy keeps only what act() needs: a fresh agent that loads it acts as the trained one,
// and its files are a small part of a checkpoint's (no replay, optimisers).
TEST(ActorCritic, SavedPolicyActsAsTheTrainedOne) {
  auto dir = testkit::scratch_dir("policy_only");
  World w(21);
  nlohmann::json config = small_ac();
  ActorCritic trained(config, w.ctx, make_regulariser("entropy", w.ctx));
  run_episodes(trained, 0, 1);  // 200 steps: 150 updates
  trained.save_policy((dir / "policy").string());
  trained.save((dir / "full").string());
  ActorCritic fresh(config, w.ctx, make_regulariser("entropy", w.ctx));
  fresh.load_policy((dir / "policy").string());
  ActorCritic untrained(config, w.ctx, make_regulariser("entropy", w.ctx));
  float obs[3] = {0.3f, -0.8f, 1.2f}, a[1], b[1], c[1];
  trained.act(obs, ActMode::deterministic, a);
  fresh.act(obs, ActMode::deterministic, b);
  untrained.act(obs, ActMode::deterministic, c);
  EXPECT_EQ(a[0], b[0]);
  EXPECT_NE(a[0], c[0]);
  auto size_of = [](const std::filesystem::path& p) {
    std::uintmax_t total = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(p))
      if (e.is_regular_file()) total += e.file_size();
    return total;
  };
  EXPECT_LT(size_of(dir / "policy") * 4, size_of(dir / "full"));
}

TEST(Gail, ReadsDemonstrationsAndResumesExactly) {
  auto dir = testkit::scratch_dir("gail");
  World w(9);
  w.ctx.demonstrations = write_demos(dir);
  nlohmann::json config = small_gail();
  Gail straight(config, w.ctx);
  EXPECT_EQ(straight.expert_samples(), 150);
  auto all = run_episodes(straight, 0, 4);
  auto ckpt = dir / "ckpt";
  std::filesystem::create_directories(ckpt);
  std::vector<float> split;
  {
    Gail first(config, w.ctx);
    split = run_episodes(first, 0, 2);
    first.save(ckpt.string());
  }
  Gail resumed(config, w.ctx);
  resumed.load(ckpt.string());
  auto rest = run_episodes(resumed, 2, 2);
  split.insert(split.end(), rest.begin(), rest.end());
  EXPECT_EQ(all, split);
  expect_same_parameters(straight.all_parameters(), resumed.all_parameters());
  Context no_demos = w.ctx;
  no_demos.demonstrations.clear();
  EXPECT_THROW(Gail(config, no_demos), std::runtime_error);
}

// GAIL's expert actions are the prior's training targets (docs/reference/paper.md, PPO and GAIL:
// the reference loads them through the same function): raw + N(0, 0.1^2) once, clipped to the
// bounds, mapped to [-1, 1]; and its discriminator steps report their accuracy on expert and
// policy samples.
// Drives `agent` on the pendulum (episode seed 1) until one of its updates reports `key`, at most
// 200 steps; returns every metric seen.
Metrics drive_pendulum_until(Agent& agent, const std::string& key) {
  Pendulum env(pendulum_config());
  float obs[3], next[3], act[1];
  Metrics seen;
  env.reset({1, Split::train, -1}, obs);
  for (int i = 0; i < 200 && !seen.count(key); ++i) {
    agent.act(obs, ActMode::explore, act);
    StepResult r = env.step(act, next);
    Metrics m = agent.observe(Transition{obs, act, r.reward, next, r.terminated, r.truncated, i == 0});
    seen.insert(m.begin(), m.end());
    std::copy(next, next + 3, obs);
  }
  return seen;
}

TEST(Gail, ExpertActionsAreThePriorsTargetsAndTheDiscriminatorReportsItsAccuracy) {
  auto dir = testkit::scratch_dir("gail_expert");
  World w(5);
  w.ctx.demonstrations = write_demos(dir);
  nlohmann::json config = small_gail();
  Gail gail(config, w.ctx);
  DemoDataOptions options;
  options.heldout_fraction = 0.0;
  options.action_noise = 0.1;
  options.seed = w.ctx.seed;
  DemoData data = load_demo_data(w.ctx.demonstrations, options);
  ASSERT_EQ(gail.expert_actions().numel(), static_cast<std::int64_t>(data.train.actions.size()));
  const float* a = gail.expert_actions().data_ptr<float>();
  EXPECT_TRUE(std::equal(a, a + data.train.actions.size(), data.train.actions.begin()));
  // Without noise: the normalised raw actions, which the noise really moved.
  Gail plain(testkit::configured<Gail>({{"generator", small_ppo()}, {"expert_action_noise", 0.0}}), w.ctx);
  const float* p = plain.expert_actions().data_ptr<float>();
  DemoReader reader(w.ctx.demonstrations);
  DemoEpisode first = reader.episode(0);
  const float low = reader.info().action_low[0], high = reader.info().action_high[0];
  EXPECT_FLOAT_EQ(p[0], std::clamp(2.0f * (first.actions[0] - low) / (high - low) - 1.0f, -1.0f, 1.0f));
  EXPECT_FALSE(std::equal(a, a + data.train.actions.size(), p));
  // Run until the generator has updated (horizon 32) and the discriminator with it.
  Metrics seen = drive_pendulum_until(gail, "disc_accuracy_expert");
  ASSERT_TRUE(seen.count("disc_accuracy_expert") && seen.count("disc_accuracy_policy"));
  for (const char* k : {"disc_accuracy_expert", "disc_accuracy_policy"}) {
    EXPECT_GE(seen[k], 0.0) << k;
    EXPECT_LE(seen[k], 1.0) << k;
  }
}

// The reward option reaches the rollouts: the same agent and episode with the reference's
// log(D) rewards are all negative, with -log(1 - D) all positive.
TEST(Gail, TheRewardOptionSetsTheSignOfTheGeneratorsRewards) {
  auto dir = testkit::scratch_dir("gail_reward_form");
  World w(5);
  w.ctx.demonstrations = write_demos(dir);
  for (const std::string form : {"log_d", "minus_log_one_minus_d"}) {
    nlohmann::json config = small_gail();
    config["reward"] = form;
    Gail gail(config, w.ctx);
    Metrics seen = drive_pendulum_until(gail, "rollout_reward");
    ASSERT_TRUE(seen.count("rollout_reward")) << form;
    if (form == "log_d")
      EXPECT_LT(seen["rollout_reward"], 0.0);
    else
      EXPECT_GT(seen["rollout_reward"], 0.0);
  }
  nlohmann::json bad = small_gail();
  bad["reward"] = "log";
  EXPECT_THROW(Gail(bad, w.ctx), std::runtime_error);
}

// docs/reference/paper.md, Optimisers (corrected after reading the reference code): every
// network's Adam is Keras' (beta1 0.9, beta2 0.999, epsilon 1e-7, lr 3e-4); only the log
// multiplier / log temperature use beta1 0.5; PPO and GAIL clip gradient norms at 5, the
// actor-critic and the prior do not.
TEST(Agents, OptimisersAsTheReferenceCodeHasThem) {
  auto options = nn::keras_adam(3e-4, 0.9);
  EXPECT_DOUBLE_EQ(options.lr(), 3e-4);
  EXPECT_DOUBLE_EQ(std::get<0>(options.betas()), 0.9);
  EXPECT_DOUBLE_EQ(std::get<1>(options.betas()), 0.999);
  EXPECT_DOUBLE_EQ(options.eps(), 1e-7);
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  auto defaults = [&](ComponentKind kind, const char* name) {
    std::vector<SchemaError> errors;
    auto resolved = registry.resolve(kind, nlohmann::json(name), &errors);
    EXPECT_TRUE(errors.empty()) << name;
    return resolved.config;
  };
  nlohmann::json ac = defaults(ComponentKind::agent, "actor_critic");
  EXPECT_EQ(ac["beta1"], 0.9);
  EXPECT_EQ(ac["lr"], 3e-4);
  EXPECT_FALSE(ac.contains("max_grad_norm"));
  EXPECT_EQ(defaults(ComponentKind::regulariser, "policy_constraint")["beta1"], 0.5);
  EXPECT_EQ(defaults(ComponentKind::regulariser, "entropy")["beta1"], 0.5);
  nlohmann::json ppo = defaults(ComponentKind::agent, "ppo");
  EXPECT_EQ(ppo["beta1"], 0.9);
  EXPECT_EQ(ppo["max_grad_norm"], 5.0);
  nlohmann::json gail = defaults(ComponentKind::agent, "gail");
  EXPECT_EQ(gail["disc_beta1"], 0.9);
  EXPECT_EQ(gail["disc_max_grad_norm"], 5.0);
  nlohmann::json prior = defaults(ComponentKind::prior, "ensemble");
  EXPECT_EQ(prior["adam_beta1"], 0.9);
  EXPECT_FALSE(prior.contains("max_grad_norm"));
}

TEST(Agents, LoadThroughTheHostWithoutWarnings) {
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  testkit::FailOnWarningLog log;
  World w(11);
  w.ctx.log = &log;
  w.ctx.demonstrations = write_demos(testkit::scratch_dir("demos"));
  std::vector<SchemaError> errors;
  auto resolved = registry.resolve(ComponentKind::agent, nlohmann::json("actor_critic"), &errors);
  ASSERT_TRUE(errors.empty());
  EXPECT_EQ(resolved.config["regulariser"]["name"], "entropy");
  EXPECT_EQ(resolved.config["warmup_steps"], 5000);
  EXPECT_EQ(resolved.config["batch_size"], 32);
  EXPECT_EQ(resolved.config["replay_capacity"], 20000);
  for (const char* reg : {"entropy", "value_penalty", "policy_constraint"}) {
    nlohmann::json block{
        {"name", "actor_critic"}, {"regulariser", reg}, {"warmup_steps", 10}, {"batch_size", 4}};
    auto agent = registry.create_as<Agent>(ComponentKind::agent, block, w.ctx);
    run_episodes(*agent, 0, 1);
  }
  nlohmann::json with_config{{"name", "actor_critic"},
                             {"regulariser", {{"name", "policy_constraint"}, {"epsilon", 0.5}}}};
  EXPECT_NO_THROW(registry.create(ComponentKind::agent, with_config, w.ctx));
  auto ppo = registry.create_as<Agent>(ComponentKind::agent, nlohmann::json{{"name", "ppo"}, {"horizon", 32}},
                                       w.ctx);
  run_episodes(*ppo, 0, 1);
  auto gail = registry.create_as<Agent>(
      ComponentKind::agent, nlohmann::json{{"name", "gail"}, {"generator", {{"horizon", 32}}}}, w.ctx);
  run_episodes(*gail, 0, 1);
  // A regulariser that needs a prior fails clearly without one.
  Context no_prior = w.ctx;
  no_prior.prior.reset();
  try {
    registry.create(ComponentKind::agent,
                    nlohmann::json{{"name", "actor_critic"}, {"regulariser", "value_penalty"}}, no_prior);
    FAIL() << "value_penalty started without a prior";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("needs an expert prior"), std::string::npos) << e.what();
  }
}

// trained_policy (a demonstrator driving with a run's best policy, for a run's own states as a
// demonstration file): through the host, it acts on every step of an episode exactly as the
// agent's deterministic test action does, squashed (SAC) and plain (the KL regularisers); a run
// it cannot rebuild, or without a best policy, is refused in one line naming the file.
TEST(TrainedPolicy, DrivesAsTheRunsTestEpisodesDoThroughTheHost) {
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  testkit::FailOnWarningLog log;
  World w(12);
  w.ctx.log = &log;
  const auto dir = testkit::scratch_dir("runs");
  for (const char* reg : {"entropy", "value_penalty"}) {
    nlohmann::json block{
        {"name", "actor_critic"}, {"regulariser", reg}, {"warmup_steps", 10}, {"batch_size", 4}};
    auto agent = registry.create_as<Agent>(ComponentKind::agent, block, w.ctx);
    run_episodes(*agent, 0, 1);  // 50 steps, 40 updates: a policy that is not its initial draw
    const auto run = dir / reg;
    agent->save_policy((run / "best" / "agent").string());
    std::ofstream(run / "config.json") << nlohmann::json{
        {"method", std::string("m_") + reg},
        {"train", {{"agent", {{"name", "actor_critic"}, {"regulariser", {{"name", reg}}}}}}}};
    // A ledger record (`ledger add --with-policy`: config.json, and best/agent copied as policy/)
    // drives the same, so a run whose folder is gone can be driven again from the ledger.
    const auto record = dir / (std::string(reg) + "_record");
    std::filesystem::create_directories(record);
    std::filesystem::copy(run / "config.json", record / "config.json");
    std::filesystem::copy(run / "best" / "agent", record / "policy",
                          std::filesystem::copy_options::recursive);
    Pendulum env(pendulum_config());
    std::vector<float> obs(env.spec().obs_bytes() / sizeof(float));
    for (const auto& source : {run, record}) {
      auto demonstrator = registry.create_as<Demonstrator>(
          ComponentKind::demonstrator, nlohmann::json{{"name", "trained_policy"}, {"run", source.string()}},
          w.ctx);
      EXPECT_EQ(demonstrator->style(), std::string("m_") + reg);
      env.reset({7, Split::test, -1}, obs.data());
      demonstrator->begin_episode(env.scene());
      int steps = 0, moved = 0;
      for (bool done = false; !done; ++steps) {
        float mine = 0, agents = 0;
        ASSERT_TRUE(demonstrator->act(obs.data(), env.scene(), &mine));
        agent->act(obs.data(), ActMode::deterministic, &agents);
        ASSERT_EQ(mine, agents) << source << " step " << steps;
        moved += std::fabs(mine) > 1e-3f;
        done = env.step(&mine, obs.data()).done();
      }
      EXPECT_EQ(steps, 50) << source;
      EXPECT_GT(moved, 0) << source;  // it acted, not a zero action throughout
    }
  }
  auto refused = [&](const nlohmann::json& config, const std::filesystem::path& run) {
    std::filesystem::create_directories(run);
    std::ofstream(run / "config.json") << config;
    try {
      registry.create(ComponentKind::demonstrator,
                      nlohmann::json{{"name", "trained_policy"}, {"run", run.string()}}, w.ctx);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(not refused)");
  };
  EXPECT_NE(refused({{"train", {{"agent", {{"name", "ppo"}}}}}}, dir / "ppo")
                .find("ppo/config.json: /train/agent is 'ppo'; trained_policy drives actor_critic and rlpd"),
            std::string::npos);
  EXPECT_NE(
      refused({{"train", {{"agent", {{"name", "actor_critic"}, {"regulariser", {{"name", "entropy"}}}}}}}},
              dir / "unfinished")
          .find("unfinished/best/agent/policy.pt: no such file"),
      std::string::npos);
}
