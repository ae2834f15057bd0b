// Learning tests on pendulum (ctest -L slow; minutes each). Thresholds (results: docs/agents.md):
//   SAC (actor_critic + entropy) mean return >= -250 over the last 10 episodes within 20,000
//   steps, 3 of 3 seeds; PPO from random to >= -600 within 300,000 steps; GAIL from a SAC
//   expert's demonstrations reaches at least half the expert's improvement over random;
//   actor_critic with an ensemble prior fitted on those demonstrations learns faster than SAC, and
//   so do RLPD (those demonstrations in half of each batch) and IBRL (that prior's mean as actor).
// Each test prints its numbers (docs/agents.md collects them).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numeric>

#include "actor_critic.h"
#include "configured.h"
#include "gail.h"
#include "host_fixture.h"
#include "pendulum.h"
#include "ppo.h"
#include "priorlab/demo_file.h"
#include "priorlab/torch/threads.h"
#include "regularisers.h"
#include "stages/episodes.h"

using namespace priorlab;
using namespace priorlab::agents;
using priorlab::classic::Pendulum;

namespace {

Pendulum make_env() { return Pendulum(nlohmann::json{{"g", 10.0}, {"max_episode_steps", 200}}); }

// The host's loop for `steps` steps (the last episode finished past them); returns per-episode
// returns.
std::vector<double> train(Agent& agent, long steps, std::uint64_t seed) {
  Pendulum env = make_env();
  EpisodeDriver driver(env);
  AgentPolicy explore(agent, ActMode::explore);
  AgentFeed feed(agent);
  std::vector<double> returns;
  for (long e = 0, step = 0; step < steps; ++e) {
    EpisodeEnd end =
        driver.run(explore, {seed * 100000 + static_cast<std::uint64_t>(e), Split::train, -1}, {&feed});
    step += end.length;
    returns.push_back(end.episode_return);
  }
  return returns;
}

double mean_of(const std::vector<double>& v, std::size_t from, std::size_t to) {
  to = std::min(to, v.size());
  return std::accumulate(v.begin() + from, v.begin() + to, 0.0) / static_cast<double>(to - from);
}
double last_mean(const std::vector<double>& v, std::size_t n = 10) {
  return mean_of(v, v.size() - n, v.size());
}

// The mean return of a policy over the test episodes; `writer` keeps them as demonstrations (in
// the environment's raw units, as the demos stage records them).
double evaluate(Policy& policy, int episodes, DemoWriter* writer = nullptr) {
  Pendulum env = make_env();
  EpisodeDriver driver(env);
  double total = 0;
  for (int e = 0; e < episodes; ++e) {
    DemoEpisode ep;
    ep.scenario = "pendulum";
    ep.style = "sac";
    ep.success = true;
    DemoRecorder recorder(ep);
    total += driver.run(policy, {777000 + static_cast<std::uint64_t>(e), Split::test, -1}, {&recorder})
                 .episode_return;
    if (writer) writer->add(ep);
  }
  return total / episodes;
}
double evaluate(Agent& agent, int episodes, DemoWriter* writer = nullptr) {
  AgentPolicy deterministic(agent, ActMode::deterministic);
  return evaluate(deterministic, episodes, writer);
}

double random_return(int episodes) {
  UniformRandomPolicy random(5, 1);
  return evaluate(random, episodes);
}

struct World {
  Pendulum env = make_env();
  Context ctx;
  explicit World(std::uint64_t seed) {
    nn::configure_threads(1);
    ctx.seed = seed;
    ctx.env_spec = &env.spec();
  }
};

// The reference's defaults (docs/reference/paper.md, Actor-critic with expert prior, Optimisers and
// Training loop) except the warm-up (pendulum needs 1000 random steps, not 5000).
nlohmann::json sac_config() { return testkit::configured<ActorCritic>({{"warmup_steps", 1000}}); }

std::filesystem::path shared_dir() {
  auto dir = std::filesystem::path(PRIORLAB_TEST_BINARY_DIR) / "test_scratch" / "learning";
  std::filesystem::create_directories(dir);
  return dir;
}

// A SAC expert's deterministic episodes (trained once; reused by the GAIL and prior tests).
std::string expert_demos(double* expert_return) {
  static std::string file;
  static double ret = 0;
  if (file.empty()) {
    World w(100);
    ActorCritic sac(
        sac_config(), w.ctx,
        std::make_shared<regularisers::Entropy>(testkit::configured<regularisers::Entropy>(), w.ctx));
    train(sac, 20000, 100);
    file = (shared_dir() / "sac_expert.h5").string();
    std::filesystem::remove(file);
    DemoWriter writer(file, w.env.spec(), "sac_expert", "sac");
    ret = evaluate(sac, 20, &writer);
    std::printf("[learning] SAC expert: %.1f over 20 deterministic episodes (demonstrations: %s)\n", ret,
                file.c_str());
  }
  *expert_return = ret;
  return file;
}

// The ensemble prior fitted on those demonstrations (fitted once; reused by the prior and IBRL
// tests), or null where the priors plugin is not built.
std::shared_ptr<Prior> expert_prior(const std::string& demos) {
  static PluginRegistry registry;  // declared first: its libraries outlive the prior
  static std::shared_ptr<Prior> prior;
  if (prior) return prior;
  testkit::load_build_plugins(registry);
  if (!registry.find(ComponentKind::prior, "ensemble")) return nullptr;
  World w(0);
  prior = registry.create_as<Prior>(ComponentKind::prior, nlohmann::json("ensemble"), w.ctx);
  auto fit_dir = shared_dir() / "prior_fit";
  std::filesystem::create_directories(fit_dir);
  prior->fit(demos, fit_dir.string());
  return prior;
}

}  // namespace

TEST(Learning, SacSolvesPendulumWithin20kStepsOnThreeSeeds) {
  int passed = 0;
  for (std::uint64_t seed : {0, 1, 2}) {
    World w(seed);
    ActorCritic sac(
        sac_config(), w.ctx,
        std::make_shared<regularisers::Entropy>(testkit::configured<regularisers::Entropy>(), w.ctx));
    auto returns = train(sac, 20000, seed);
    const double last = last_mean(returns);
    std::printf("[learning] SAC seed %llu: mean return of the last 10 episodes %.1f (first 10: %.1f)\n",
                static_cast<unsigned long long>(seed), last, mean_of(returns, 0, 10));
    RecordProperty("sac_seed_" + std::to_string(seed), std::to_string(last));
    passed += last >= -250.0;
  }
  EXPECT_EQ(passed, 3);
}

TEST(Learning, PpoImprovesFromRandomToMinus600Within300kSteps) {
  World w(0);
  Ppo ppo(testkit::configured<Ppo>(), w.ctx);
  auto returns = train(ppo, 300000, 0);
  const double first = mean_of(returns, 0, 10), last = last_mean(returns);
  std::printf("[learning] PPO: first 10 episodes %.1f, last 10 %.1f (%zu episodes)\n", first, last,
              returns.size());
  EXPECT_GE(last, -600.0);
}

TEST(Learning, GailReachesHalfTheExpertsImprovementOverRandom) {
  double expert = 0;
  const std::string demos = expert_demos(&expert);
  const double random = random_return(20);
  // PRIORLAB_LEARNING_SEED reruns it with another seed (how stable the result is).
  const char* seed_env = std::getenv("PRIORLAB_LEARNING_SEED");
  const std::uint64_t seed = seed_env ? std::stoull(seed_env) : 0;
  World w(seed);
  w.ctx.demonstrations = demos;
  Gail gail(testkit::configured<Gail>(), w.ctx);
  auto returns = train(gail, 300000, seed);
  const double last = last_mean(returns), eval = evaluate(gail, 20);
  const double needed = random + 0.5 * (expert - random);
  std::printf(
      "[learning] GAIL seed %llu: random %.1f, expert %.1f, needed %.1f; GAIL last 10 training episodes "
      "%.1f, deterministic %.1f\n",
      static_cast<unsigned long long>(seed), random, expert, needed, last, eval);
  EXPECT_GE(std::max(last, eval), needed);
}

TEST(Learning, AnExpertPriorMakesTheActorCriticLearnFaster) {
  double expert = 0;
  auto prior = expert_prior(expert_demos(&expert));
  if (!prior) GTEST_SKIP() << "the priors plugin is not built";
  const long steps = 6000;
  // The policy constraint holds KL(pi || prior) under eps whatever the rewards' scale, so it is
  // the variant this test asserts on. The value penalty's alpha (0.002) is the paper's for +-1
  // rewards per episode; pendulum pays up to -16 per step, so there the penalty is too small to
  // move the policy, and its result is printed, not asserted (docs/agents.md).
  std::vector<double> with, penalty, without;
  for (std::uint64_t seed : {0, 1, 2}) {
    World a(seed), b(seed), c(seed);
    a.ctx.prior = prior;
    c.ctx.prior = prior;
    ActorCritic pc(sac_config(), a.ctx,
                   std::make_shared<regularisers::PolicyConstraint>(
                       testkit::configured<regularisers::PolicyConstraint>(), a.ctx));
    ActorCritic vp(sac_config(), c.ctx,
                   std::make_shared<regularisers::ValuePenalty>(
                       testkit::configured<regularisers::ValuePenalty>(), c.ctx));
    ActorCritic sac(
        sac_config(), b.ctx,
        std::make_shared<regularisers::Entropy>(testkit::configured<regularisers::Entropy>(), b.ctx));
    auto rp = train(pc, steps, seed), rv = train(vp, steps, seed), rs = train(sac, steps, seed);
    // Mean return of the episodes after the warm-up (episodes 6..30).
    with.push_back(mean_of(rp, 5, rp.size()));
    penalty.push_back(mean_of(rv, 5, rv.size()));
    without.push_back(mean_of(rs, 5, rs.size()));
    std::printf(
        "[learning] seed %llu, episodes 6-30: policy_constraint + ensemble prior %.1f, value_penalty + "
        "ensemble prior %.1f, SAC %.1f\n",
        static_cast<unsigned long long>(seed), with.back(), penalty.back(), without.back());
  }
  auto mean3 = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / 3; };
  const double m_with = mean3(with), m_without = mean3(without);
  std::printf(
      "[learning] over 3 seeds: policy_constraint + prior %.1f, value_penalty + prior %.1f, SAC %.1f\n",
      m_with, mean3(penalty), m_without);
  EXPECT_GT(m_with, m_without);
}

// The baselines after the paper (docs/agents.md) on the SAC expert's demonstrations (their rewards
// recorded as the environment gave them): RLPD with half of each batch from them, IBRL with the
// ensemble prior's mean as its imitation actor, against SAC, same seeds and budget as the test
// above. Each must beat SAC's mean return over episodes 6-30 across three seeds.
TEST(Learning, RlpdAndIbrlLearnFasterThanSacFromTheExpertsDemonstrations) {
  double expert = 0;
  const std::string demos = expert_demos(&expert);
  {
    DemoReader reader(demos);
    ASSERT_FALSE(reader.episode(0).rewards_recomputed) << "the expert's rewards were not recorded";
  }
  auto prior = expert_prior(demos);
  if (!prior) GTEST_SKIP() << "the priors plugin is not built";
  const long steps = 6000;
  auto entropy = [](const Context& ctx) {
    return std::make_shared<regularisers::Entropy>(testkit::configured<regularisers::Entropy>(), ctx);
  };
  std::vector<double> rlpd, ibrl, sac;
  for (std::uint64_t seed : {0, 1, 2}) {
    World a(seed), b(seed), c(seed);
    a.ctx.demonstrations = demos;
    b.ctx.prior = prior;
    auto rlpd_config = sac_config();
    rlpd_config["demo_ratio"] = 0.5;
    rlpd_config["critic_layer_norm"] = true;
    auto ibrl_config = sac_config();
    ibrl_config["imitation_actor"] = "prior_mean";
    ActorCritic r(rlpd_config, a.ctx, entropy(a.ctx)), i(ibrl_config, b.ctx, entropy(b.ctx)),
        s(sac_config(), c.ctx, entropy(c.ctx));
    auto rr = train(r, steps, seed), ri = train(i, steps, seed), rs = train(s, steps, seed);
    rlpd.push_back(mean_of(rr, 5, rr.size()));
    ibrl.push_back(mean_of(ri, 5, ri.size()));
    sac.push_back(mean_of(rs, 5, rs.size()));
    std::printf("[learning] seed %llu, episodes 6-30: RLPD %.1f, IBRL %.1f, SAC %.1f (expert %.1f)\n",
                static_cast<unsigned long long>(seed), rlpd.back(), ibrl.back(), sac.back(), expert);
  }
  auto mean3 = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / 3; };
  std::printf("[learning] over 3 seeds: RLPD %.1f, IBRL %.1f, SAC %.1f\n", mean3(rlpd), mean3(ibrl),
              mean3(sac));
  EXPECT_GT(mean3(rlpd), mean3(sac));
  EXPECT_GT(mean3(ibrl), mean3(sac));
}
