// The update benchmark in one process (ctest -L bench): the matmul FLOP rate, one
// value-penalty update at batch 32 of the paper's networks with a real ensemble prior (fitted for
// one epoch on synthetic demonstrations), the same update done "plain"
// (prior on every batch, separate encoder passes), and environment step + update per second.
// Prints one JSON line; docs/agents.md quotes it.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "actor_critic.h"
#include "host_fixture.h"
#include "priorlab/demo_file.h"
#include "priorlab/episode.h"
#include "priorlab/torch/threads.h"

using namespace priorlab;
using namespace priorlab::agents;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double matmul_gflops() {
  torch::NoGradGuard no_grad;
  auto a = torch::randn({1024, 1024}), b = torch::randn({1024, 1024}), c = torch::empty({1024, 1024});
  for (int i = 0; i < 3; ++i) torch::mm_out(c, a, b);
  const int reps = 20;
  double t0 = now();
  for (int i = 0; i < reps; ++i) torch::mm_out(c, a, b);
  return 2.0 * 1024 * 1024 * 1024 * reps / (now() - t0) / 1e9;
}

// FLOPs of one optimised update at batch 32 (same count as tools/bench_update_reference.py).
double update_gflop(int batch, int actions) {
  const double convs[4][3] = {{9, 16, 26}, {16, 64, 12}, {64, 128, 5}, {128, 256, 2}};
  double enc = 0;
  for (auto& c : convs) enc += c[0] * 9 * c[1] * c[2] * c[2];
  const double enc_bwd = 2 * enc - convs[0][0] * 9 * convs[0][1] * convs[0][2] * convs[0][2];
  const double pol = 256 * 128 + 128 * 32 + 32 * 2 * actions, q = actions * 64 + 320 * 128 + 128 * 32 + 32,
               v = 256 * 128 + 128 * 32 + 32;
  const double fwd = 5 * enc + pol + 4 * q + 2 * v, bwd = 4 * enc_bwd + 2 * pol + 8 * q + 2 * v;
  return 2.0 * batch * (fwd + bwd) / 1e9;
}

}  // namespace

TEST(Bench, ValuePenaltyUpdateOnTheDrivingTask) {
  nn::configure_threads(1);
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  if (!registry.find(ComponentKind::environment, "left_turn") ||
      !registry.find(ComponentKind::prior, "ensemble"))
    GTEST_SKIP() << "needs env_sumo (left_turn) and the priors plugin";
  testkit::FailOnWarningLog log;
  Context ctx;
  ctx.log = nullptr;
  ctx.threads = 1;
  auto env = registry.create_as<Environment>(ComponentKind::environment, nlohmann::json("left_turn"), ctx);
  const EnvSpec& spec = env->spec();
  ctx.env_spec = &spec;
  auto dir = testkit::scratch_dir("bench");
  {
    DemoWriter writer((dir / "demos.h5").string(), spec, "synthetic", "noise");
    std::mt19937 rng(1);
    for (int e = 0; e < 4; ++e) {
      DemoEpisode ep;
      ep.scenario = "left_turn";
      ep.success = true;
      ep.length = 16;
      ep.obs.resize(ep.length * spec.obs_bytes());
      for (auto& b : ep.obs) b = static_cast<unsigned char>(rng());
      for (long t = 0; t < ep.length * spec.action_dim; ++t)
        ep.actions.push_back(spec.action_low.empty() ? 0.0f
                                                     : 0.5f * (spec.action_low[t % spec.action_dim] +
                                                               spec.action_high[t % spec.action_dim]));
      writer.add(ep);
    }
  }
  auto prior = registry.create_as<Prior>(ComponentKind::prior,
                                         nlohmann::json{{"name", "ensemble"}, {"epochs", 1}}, ctx);
  prior->fit((dir / "demos.h5").string(), dir.string());
  ctx.prior = prior;

  const double gflops = matmul_gflops();
  nlohmann::json out{{"matmul_gflops", gflops}, {"update_gflop", update_gflop(32, spec.action_dim)}};
  for (bool plain : {false, true}) {
    nlohmann::json config{{"name", "actor_critic"},
                          {"regulariser", "value_penalty"},
                          {"warmup_steps", 200},
                          {"cache_prior", !plain},
                          {"shared_encoder", !plain}};
    auto agent = registry.create_as<Agent>(ComponentKind::agent, config, ctx);
    // Per step: act + step (from the end of the previous step, resets excluded) and observe.
    struct Clock : EpisodeObserver {
      Agent& agent;
      double last = 0, update_s = 0, total_s = 0;
      int updates = 0, steps = 0;
      explicit Clock(Agent& a) : agent(a) {}
      void on_begin(const Environment&, const void*) override { last = now(); }
      void on_step(const Environment&, const StepView& v) override {
        double t1 = now();
        bool did = !agent.observe(v.transition()).empty();
        double t2 = now();
        if (did && ++updates > 5) {  // the first updates warm the allocator up
          update_s += t2 - t1;
          total_s += t2 - last;
          ++steps;
        }
        last = now();
      }
    } clock(*agent);
    EpisodeDriver driver(*env);
    AgentPolicy explore(*agent, ActMode::explore);
    EpisodeLimits limits;
    limits.stop = [&] { return clock.updates >= 30; };
    for (long episode = 0; clock.updates < 30; ++episode)
      driver.run(explore, {static_cast<std::uint64_t>(episode + 1), Split::train, -1}, {&clock}, limits);
    const double update_s = clock.update_s, total_s = clock.total_s;
    const int steps = clock.steps;
    const std::string key = plain ? "plain_" : "";
    out[key + "update_ms"] = 1e3 * update_s / steps;
    out[key + "steps_per_s"] = steps / total_s;
  }
  out["fraction_of_matmul_rate"] =
      out["update_gflop"].get<double>() / (out["update_ms"].get<double>() / 1e3) / gflops;
  std::printf("[bench] %s\n", out.dump().c_str());
  env->close();
}
