#include "bench.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>
#include <vector>

#include "priorlab/agent.h"
#include "priorlab/environment.h"
#include "priorlab/prior.h"
#include "priorlab/demo_file.h"
#include "stage.h"

namespace priorlab {
namespace fs = std::filesystem;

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
  // Resets (a new simulation and its warm-up) are timed apart from the episodes' steps.
  double reset_s = 0;
  double start = monotonic_seconds();
  for (long i = 0; i < steps; ++i) {
    for (auto& a : action) a = uniform(rng);
    StepResult r = env->step(action.data(), obs.data());
    if (r.done()) {
      ++episodes;
      double t = monotonic_seconds();
      env->reset({mix_seed(seed, episodes), Split::train, -1}, obs.data());
      reset_s += monotonic_seconds() - t;
    }
  }
  double elapsed = monotonic_seconds() - start;
  json out = {{"env", spec.name}, {"steps", steps}, {"episodes", episodes},
              {"steps_per_s", steps / elapsed}, {"step_us", 1e6 * elapsed / steps},
              {"episode_step_us", 1e6 * (elapsed - reset_s) / steps},
              {"reset_ms", episodes ? 1e3 * reset_s / episodes : 0.0}};
  for (const auto& [k, v] : env->profile()) out[k] = v;
  env->close();
  return out;
}

namespace {
// A prior fitted just enough to answer queries: on ten short episodes of random driving, for one
// epoch when the prior has an "epochs" parameter. Its query cost does not depend on its fit.
std::shared_ptr<Prior> fitted_for_bench(PluginRegistry& registry, Environment& env, const json& prior_block,
                                        const Context& ctx) {
  json block = prior_block.is_string() ? json{{"name", prior_block.get<std::string>()}} : prior_block;
  if (const LoadedComponent* c = registry.find(ComponentKind::prior, block.value("name", std::string()))) {
    const json& props = c->schema.document().value("properties", json::object());
    if (props.contains("epochs") && !block.contains("epochs")) block["epochs"] = 1;
  }
  auto prior = registry.create_as<Prior>(ComponentKind::prior, block, ctx);
  fs::path dir = fs::temp_directory_path() / ("priorlab-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const EnvSpec& spec = env.spec();
  {
    DemoWriter writer((dir / "demos.h5").string(), spec, "random", "bench");
    std::vector<unsigned char> obs(spec.obs_bytes());
    std::vector<float> action(spec.action_dim);
    std::mt19937_64 rng(ctx.seed);
    std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
    for (int e = 0; e < 10; ++e) {
      DemoEpisode episode;
      episode.scenario = spec.name;
      episode.style = "bench";
      episode.success = true;
      env.reset({mix_seed(ctx.seed, 100 + e), Split::train, -1}, obs.data());
      for (int t = 0; t < 20; ++t) {
        for (auto& a : action) a = uniform(rng);
        episode.obs.insert(episode.obs.end(), obs.begin(), obs.end());
        for (int d = 0; d < spec.action_dim; ++d)
          episode.actions.push_back(raw_action(action[d], spec.action_low.empty() ? -1.0f : spec.action_low[d],
                                               spec.action_high.empty() ? 1.0f : spec.action_high[d]));
        ++episode.length;
        if (env.step(action.data(), obs.data()).done()) break;
      }
      writer.add(episode);
    }
  }
  prior->fit((dir / "demos.h5").string(), dir.string());
  fs::remove_all(dir);
  return prior;
}
}  // namespace

namespace {
// The image encoder's implementation as the torch plugins will read it (torch_common's
// onednn_encoder.h): "default" unless PRIORLAB_ENCODER_BACKEND names one.
std::string bench_encoder_name() {
  const char* env = std::getenv("PRIORLAB_ENCODER_BACKEND");
  return env && *env ? env : "default";
}
}  // namespace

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
  if (!prior_block.is_null()) ctx.prior = fitted_for_bench(registry, *env, prior_block, ctx);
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
  // The first updates pay for the allocator's and the kernels' first touches: not timed.
  for (int skipped = 0; skipped < 5;) skipped += feed(&dt) ? 1 : 0;
  std::vector<double> times;
  while (static_cast<int>(times.size()) < updates)
    if (feed(&dt)) times.push_back(1e3 * dt);
  double total = 0;
  for (double t : times) total += t;
  // The mean is the figure the targets use; the median says how much of it is the machine's
  // noise (another process, a page fault storm) rather than the update.
  std::sort(times.begin(), times.end());
  const double median = times.size() % 2 ? times[times.size() / 2]
                                         : 0.5 * (times[times.size() / 2 - 1] + times[times.size() / 2]);
  return {{"update_ms", total / static_cast<double>(times.size())}, {"update_ms_median", median},
          {"update_ms_min", times.front()}, {"updates", times.size()}, {"warmup_transitions", warmup},
          {"threads", threads}, {"encoder", bench_encoder_name()}};
}

}  // namespace priorlab
