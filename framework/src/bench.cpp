#include "bench.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>
#include <vector>

#include "priorlab/agent.h"
#include "episodes.h"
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
  // Resets (a new simulation and its warm-up) are timed apart from the episodes' steps.
  ResetTimer clock(*env);
  EpisodeDriver driver(*env);
  UniformRandomPolicy random(seed, spec.action_dim);
  long episodes = 0, taken = 0;
  while (taken < steps) {
    EpisodeLimits limits;
    limits.max_steps = steps - taken;
    EpisodeEnd end = driver.run(random, {seeds::bench_episode(seed, episodes), Split::train, -1}, {&clock}, limits);
    taken += end.length;
    if (end.done()) ++episodes;
  }
  const double elapsed = clock.elapsed_s();
  json out = {{"env", spec.name}, {"steps", steps}, {"episodes", episodes},
              {"steps_per_s", steps / elapsed}, {"step_us", 1e6 * elapsed / steps},
              {"episode_step_us", 1e6 * (elapsed - clock.reset_s()) / steps},
              {"reset_ms", clock.resets() ? 1e3 * clock.reset_s() / static_cast<double>(clock.resets()) : 0.0}};
  for (const auto& [k, v] : env->profile()) out[k] = v;
  env->close();
  return out;
}

namespace {
// Demonstrations and a prior fitted just enough to answer queries, in `dir` as the demos and
// prior stages leave them: ten short episodes of random driving, and the prior fitted on them
// for one epoch when it has an "epochs" parameter (its query cost does not depend on its fit).
// Returns the prior's block as it was fitted (completed with its schema's defaults).
json fit_for_bench(PluginRegistry& registry, Environment& env, const json& prior_block, const Context& ctx,
                   const fs::path& dir) {
  const EnvSpec& spec = env.spec();
  fs::create_directories(dir / "demos");
  {
    DemoWriter writer((dir / "demos" / "demos.h5").string(), spec, "random", "bench");
    EpisodeDriver driver(env);
    UniformRandomPolicy random(ctx.seed, spec.action_dim);
    EpisodeLimits limits;
    limits.max_steps = 20;
    for (int e = 0; e < 10; ++e) {
      DemoEpisode episode;
      episode.scenario = spec.name;
      episode.style = "bench";
      episode.success = true;
      DemoRecorder recorder(episode);
      driver.run(random, {seeds::bench_fit_episode(ctx.seed, e), Split::train, -1}, {&recorder}, limits);
      writer.add(episode);
    }
  }
  if (prior_block.is_null()) return prior_block;
  json block = prior_block;
  const std::string name = block.value("name", std::string());
  const LoadedComponent* component = registry.find(ComponentKind::prior, name);
  if (!component) throw UserError("--prior: no prior named '" + name + "'");
  const json& props = component->schema.document().value("properties", json::object());
  if (props.contains("epochs") && !block.contains("epochs")) block["epochs"] = 1;
  block = component->schema.with_defaults(block);
  Context c = ctx;
  c.seed = mix_seed(block.at("seed").get<std::uint64_t>(), seeds::prior);
  c.env_spec = &spec;
  c.work_dir = (dir / "prior").string();
  auto prior = registry.create_as<Prior>(ComponentKind::prior, block, c);
  prior->fit((dir / "demos" / "demos.h5").string(), (dir / "prior").string());
  fs::create_directories(dir / "prior" / "prior");
  prior->save((dir / "prior" / "prior").string());
  return block;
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
  ctx.factory = &registry;
  auto env = registry.create_as<Environment>(ComponentKind::environment, env_block, ctx);
  const EnvSpec& spec = env->spec();
  // The agent assembled as a run's is, from a stage spec whose inputs are the bench's own
  // demonstrations and prior.
  fs::path dir = fs::temp_directory_path() / ("priorlab-bench-" + std::to_string(::getpid()));
  std::shared_ptr<Agent> agent;
  try {
    json prior = prior_block.is_string() ? json{{"name", prior_block.get<std::string>()}} : prior_block;
    prior = fit_for_bench(registry, *env, prior, ctx, dir);
    json stage_spec = {{"run", {{"seed", seed}, {"train", {{"agent", agent_block}}}}},
                       {"inputs", {{"demos", (dir / "demos").string()}}}};
    if (!prior.is_null()) {
      stage_spec["run"]["prior"] = prior;
      stage_spec["inputs"]["prior"] = (dir / "prior").string();
    }
    agent = assemble_run_agent(registry, stage_spec, spec, ctx);
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  fs::remove_all(dir);

  // Timing observe() alone, in three phases: fill until the first update (at most max_warmup
  // transitions), five updates untimed (the allocator's and the kernels' first touches), then
  // `updates` timed ones.
  struct Timer : EpisodeObserver {
    Agent& agent;
    long transitions = 0, warmup = -1;
    int skipped = 0;
    std::vector<double> times;
    explicit Timer(Agent& a) : agent(a) {}
    void on_step(const Environment&, const StepView& v) override {
      double start = monotonic_seconds();
      bool did = !agent.observe(v.transition()).empty();
      double dt = monotonic_seconds() - start;
      ++transitions;
      if (!did) return;
      if (warmup < 0) warmup = transitions;
      else if (skipped < 5) ++skipped;
      else times.push_back(1e3 * dt);
    }
  } timer(*agent);
  EpisodeDriver driver(*env);
  AgentPolicy explore(*agent, ActMode::explore);
  EpisodeLimits limits;
  limits.stop = [&] {
    return static_cast<int>(timer.times.size()) >= updates || (timer.warmup < 0 && timer.transitions >= max_warmup);
  };
  for (long episode = 0; !limits.stop(); ++episode)
    driver.run(explore, {seeds::bench_episode(seed, episode), Split::train, -1}, {&timer}, limits);
  if (timer.warmup < 0)
    throw UserError("agent " + agent_block.dump() + " made no update in " + std::to_string(max_warmup) +
                    " transitions (--max-warmup)");
  std::vector<double>& times = timer.times;
  double total = 0;
  for (double t : times) total += t;
  // The mean is the figure the targets use; the median says how much of it is the machine's
  // noise (another process, a page fault storm) rather than the update.
  std::sort(times.begin(), times.end());
  const double median = times.size() % 2 ? times[times.size() / 2]
                                         : 0.5 * (times[times.size() / 2 - 1] + times[times.size() / 2]);
  return {{"update_ms", total / static_cast<double>(times.size())}, {"update_ms_median", median},
          {"update_ms_min", times.front()}, {"updates", times.size()}, {"warmup_transitions", timer.warmup},
          {"threads", threads}, {"encoder", bench_encoder_name()}};
}

}  // namespace priorlab
