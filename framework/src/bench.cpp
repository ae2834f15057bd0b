#include "bench.h"

#include <random>
#include <vector>

#include "priorlab/agent.h"
#include "priorlab/environment.h"
#include "priorlab/prior.h"
#include "stage.h"

namespace priorlab {

namespace {
struct NullLog : Log {
  void write(LogLevel level, const std::string& source, const std::string& message) override {
    if (level >= LogLevel::warning) std::fprintf(stderr, "%s: %s\n", source.c_str(), message.c_str());
  }
};
}  // namespace

json bench_env(PluginRegistry& registry, const json& env_block, long steps, std::uint64_t seed) {
  NullLog log;
  Context ctx;
  ctx.seed = seed;
  ctx.log = &log;
  auto env = registry.create_as<Environment>(ComponentKind::environment, env_block, ctx);
  const EnvSpec& spec = env->spec();
  std::vector<unsigned char> obs(spec.obs_bytes());
  std::vector<float> action(spec.action_dim);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  long episodes = 0;
  env->reset({mix_seed(seed, 0), Split::train, -1}, obs.data());
  env->reset_profile();
  double start = monotonic_seconds();
  for (long i = 0; i < steps; ++i) {
    for (auto& a : action) a = uniform(rng);
    StepResult r = env->step(action.data(), obs.data());
    if (r.done()) {
      ++episodes;
      env->reset({mix_seed(seed, episodes), Split::train, -1}, obs.data());
    }
  }
  double elapsed = monotonic_seconds() - start;
  json out = {{"env", spec.name}, {"steps", steps}, {"episodes", episodes},
              {"steps_per_s", steps / elapsed}, {"step_us", 1e6 * elapsed / steps}};
  for (const auto& [k, v] : env->profile()) out[k] = v;
  env->close();
  return out;
}

json bench_update(PluginRegistry& registry, const json& env_block, const json& agent_block,
                  const json& prior_block, int updates, std::uint64_t seed, int threads,
                  long max_warmup) {
  NullLog log;
  Context ctx;
  ctx.seed = seed;
  ctx.threads = threads;
  ctx.log = &log;
  auto env = registry.create_as<Environment>(ComponentKind::environment, env_block, ctx);
  const EnvSpec& spec = env->spec();
  ctx.env_spec = &spec;
  if (!prior_block.is_null()) ctx.prior = registry.create_as<Prior>(ComponentKind::prior, prior_block, ctx);
  auto agent = registry.create_as<Agent>(ComponentKind::agent, agent_block, ctx);
  std::vector<unsigned char> obs(spec.obs_bytes()), next(spec.obs_bytes());
  std::vector<float> action(spec.action_dim);
  long transitions = 0, episodes = 0;
  bool first = true;
  env->reset({mix_seed(seed, 0), Split::train, -1}, obs.data());
  // One environment step and one observe(); returns whether the agent updated and how long
  // observe() took.
  auto feed = [&](double* seconds) {
    agent->act(obs.data(), ActMode::explore, action.data());
    StepResult r = env->step(action.data(), next.data());
    Transition t{obs.data(), action.data(), r.reward, next.data(), r.terminated, r.truncated, first};
    double start = monotonic_seconds();
    bool did = !agent->observe(t).empty();
    *seconds = monotonic_seconds() - start;
    first = false;
    std::swap(obs, next);
    if (r.done()) {
      env->reset({mix_seed(seed, ++episodes), Split::train, -1}, obs.data());
      first = true;
    }
    ++transitions;
    return did;
  };
  double dt = 0;
  bool updated = false;
  while (!updated && transitions < max_warmup) updated = feed(&dt);
  if (!updated)
    throw UserError("agent " + agent_block.dump() + " made no update in " + std::to_string(max_warmup) +
                    " transitions (--max-warmup)");
  long warmup = transitions;
  double total = 0;
  int timed = 0;
  while (timed < updates) {
    if (feed(&dt)) {
      total += dt;
      ++timed;
    }
  }
  return {{"update_ms", 1e3 * total / timed}, {"updates", timed}, {"warmup_transitions", warmup},
          {"threads", threads}};
}

}  // namespace priorlab
