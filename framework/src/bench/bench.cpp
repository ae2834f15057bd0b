#include "bench/bench.h"
#include "core/kernels.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <dlfcn.h>
#include <unistd.h>
#include <vector>

#include "priorlab/agent.h"
#include "priorlab/demo_file.h"
#include "priorlab/prior.h"
#include "stages/episodes.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {
struct NullLog : Log {
  void write(LogLevel level, const std::string& source, const std::string& message) override {
    if (level >= LogLevel::warning) std::fprintf(stderr, "%s: %s\n", source.c_str(), message.c_str());
  }
};

Context bench_context(PluginRegistry& registry, Log& log, std::uint64_t seed, int threads) {
  Context ctx;
  ctx.seed = seed;
  ctx.threads = threads;
  ctx.log = &log;
  ctx.factory = &registry;
  return ctx;
}

// The prior of a manifest's prior block, made as the prior stage makes it (seed, environment,
// work folder), and its block completed with its schema's defaults.
std::pair<std::shared_ptr<Prior>, json> make_prior(PluginRegistry& registry, const json& prior_block,
                                                   const Context& ctx, const EnvSpec& spec,
                                                   const fs::path& work_dir) {
  json block = prior_plugin_block(prior_block);
  const std::string name = block.value("name", std::string());
  const LoadedComponent* component = registry.find(ComponentKind::prior, name);
  if (!component) throw UserError("--prior: no prior named '" + name + "'");
  Context c = ctx;
  c.seed = prior_fit_seed(prior_block);
  c.env_spec = &spec;
  c.work_dir = work_dir.string();
  auto prior = registry.create_as<Prior>(ComponentKind::prior, block, c);
  return {std::move(prior), component->schema.with_defaults(block)};
}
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
    EpisodeEnd end =
        driver.run(random, {seeds::bench_episode(seed, episodes), Split::train, -1}, {&clock}, limits);
    taken += end.length;
    if (end.done()) ++episodes;
  }
  const double elapsed = clock.elapsed_s();
  json out = {
      {"env", spec.name},
      {"steps", steps},
      {"episodes", episodes},
      {"steps_per_s", steps / elapsed},
      {"step_us", 1e6 * elapsed / steps},
      {"episode_step_us", 1e6 * (elapsed - clock.reset_s()) / steps},
      {"reset_ms", clock.resets() ? 1e3 * clock.reset_s() / static_cast<double>(clock.resets()) : 0.0}};
  for (const auto& [k, v] : env->profile()) out[k] = v;
  env->close();
  return out;
}

namespace {
// Episodes of random driving of at most `length` steps each, written as demonstrations: `episodes`
// of them, and more until `frames_wanted` frames are written.
void write_random_demos(Environment& env, const Context& ctx, const fs::path& file, int episodes,
                        long length = 20, long frames_wanted = 0) {
  const EnvSpec& spec = env.spec();
  DemoWriter writer(file.string(), spec, "random", "bench");
  EpisodeDriver driver(env);
  UniformRandomPolicy random(ctx.seed, spec.action_dim);
  EpisodeLimits limits;
  limits.max_steps = length;
  long frames = 0;
  for (int e = 0; e < episodes || frames < frames_wanted; ++e) {
    DemoEpisode episode;
    episode.scenario = spec.name;
    episode.style = "bench";
    episode.success = true;
    DemoRecorder recorder(episode);
    frames +=
        driver.run(random, {seeds::bench_fit_episode(ctx.seed, e), Split::train, -1}, {&recorder}, limits)
            .length;
    writer.add(episode);
  }
  writer.close();
}

// Demonstrations and a prior fitted just enough to answer queries, in `dir` as the demos and
// prior stages leave them: ten short episodes of random driving for the agent (GAIL's expert
// samples, the input of BC and of ours) and the prior fitted, with its block as given (the bench
// sets none of a plugin's keys), on the first two of them, so that any prior's full fit takes
// seconds; what a query costs does not depend on what it learnt.
// Returns the prior's block as it was fitted (completed with its schema's defaults).
json fit_for_bench(PluginRegistry& registry, Environment& env, const json& prior_block, const Context& ctx,
                   const fs::path& dir) {
  fs::create_directories(dir / "demos");
  write_random_demos(env, ctx, dir / "demos" / "demos.h5", 10);
  if (prior_block.is_null()) return prior_block;
  fs::create_directories(dir / "prior_fit");
  write_random_demos(env, ctx, dir / "prior_fit" / "demos.h5", 2);
  auto [prior, block] = make_prior(registry, prior_block, ctx, env.spec(), dir / "prior");
  prior->fit((dir / "prior_fit" / "demos.h5").string(), (dir / "prior").string());
  fs::create_directories(dir / "prior" / "prior");
  prior->save((dir / "prior" / "prior").string());
  block["seed"] = prior_block.value("seed", 0);
  return block;
}

// The settings that tune the kernels and the allocator, as the process had them: every variable
// of these families that is set (the bench compares configurations, so the figures carry theirs).
json tuning_environment() {
  json out = json::object();
  for (char** e = environ; e && *e; ++e) {
    std::string entry = *e;
    auto eq = entry.find('=');
    if (eq == std::string::npos) continue;
    std::string name = entry.substr(0, eq);
    for (const char* family :
         {"PRIORLAB_", "OMP_", "OPENBLAS_", "MKL_", "MALLOC_", "DNNL_", "ONEDNN_", "GOMP_", "ATEN_"})
      if (name.rfind(family, 0) == 0) out[name] = entry.substr(eq + 1);
  }
  return out;
}
}  // namespace

// The matmul census of every loaded library that offers one (torch plugins: the agent's and the
// prior's encoders; framework/torch_common/matmul_census.h): counting switched on around each
// timed update, and at the end each library's tally with its floor.
class MatmulCensus {
 public:
  explicit MatmulCensus(const PluginRegistry& registry) {
    const json libraries = registry.libraries();
    for (const auto& [file, info] : libraries.items()) {
      // Already loaded by the registry: RTLD_NOLOAD only finds its handle.
      void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_NOLOAD);
      if (!handle) continue;
      auto count = reinterpret_cast<void (*)(int)>(::dlsym(handle, "priorlab_matmul_census_count"));
      auto floor = reinterpret_cast<char* (*)(int)>(::dlsym(handle, "priorlab_matmul_census_floor"));
      if (count && floor) libraries_.push_back({info.value("library", file), count, floor});
      ::dlclose(handle);  // the registry's own handle keeps it loaded
    }
  }
  void count(bool on) {
    for (auto& l : libraries_) l.count(on ? 1 : 0);
  }
  // Every library's shapes (tagged with the library) and the totals over them.
  json floor(int updates) {
    json shapes = json::array();
    double gflop = 0, floor_ms = 0, inside_ms = 0;
    for (auto& l : libraries_) {
      char* text = l.floor(updates);
      if (!text) continue;
      json one = json::parse(text);
      std::free(text);
      if (one.contains("error"))
        throw std::runtime_error("matmul floor (" + l.name + "): " + one["error"].get<std::string>());
      for (auto shape : one["shapes"]) {
        shape["library"] = l.name;
        shapes.push_back(shape);
      }
      gflop += one["gflop_per_update"].get<double>();
      floor_ms += one["floor_ms"].get<double>();
      inside_ms += one["matmul_ms_in_update"].get<double>();
    }
    return {{"shapes", shapes},
            {"gflop_per_update", gflop},
            {"matmul_ms_in_update", inside_ms},
            {"floor_ms", floor_ms},
            {"best_gflops", floor_ms > 0 ? gflop / floor_ms * 1e3 : 0.0}};
  }
  bool empty() const { return libraries_.empty(); }

 private:
  struct Library {
    std::string name;
    void (*count)(int);
    char* (*floor)(int);
  };
  std::vector<Library> libraries_;
};

json bench_update(PluginRegistry& registry, const json& env_block, const json& agent_block,
                  const json& prior_block, int updates, std::uint64_t seed, int threads, long max_warmup) {
  NullLog log;
  const Context ctx = bench_context(registry, log, seed, threads);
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
  // The timed updates also run with the matmul census counting: its time per call is measured
  // with a wait after each (oneDNN runs them synchronously on the CPU anyway).
  MatmulCensus census(registry);
  struct Timer : EpisodeObserver {
    Agent& agent;
    MatmulCensus& census;
    long transitions = 0, warmup = -1;
    int skipped = 0;
    std::vector<double> times;
    Timer(Agent& a, MatmulCensus& c) : agent(a), census(c) {}
    void on_step(const Environment&, const StepView& v) override {
      const bool timed = warmup >= 0 && skipped >= 5;
      if (timed) census.count(true);
      double start = monotonic_seconds();
      bool did = !agent.observe(v.transition()).empty();
      double dt = monotonic_seconds() - start;
      if (timed) census.count(false);
      ++transitions;
      if (!did) return;
      if (warmup < 0)
        warmup = transitions;
      else if (skipped < 5)
        ++skipped;
      else
        times.push_back(1e3 * dt);
    }
  } timer(*agent, census);
  EpisodeDriver driver(*env);
  AgentPolicy explore(*agent, ActMode::explore);
  EpisodeLimits limits;
  limits.stop = [&] {
    return static_cast<int>(timer.times.size()) >= updates ||
           (timer.warmup < 0 && timer.transitions >= max_warmup);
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
  const double mean = total / static_cast<double>(times.size());
  json out = {{"update_ms", mean},
              {"update_ms_median", median},
              {"update_ms_min", times.front()},
              {"updates", times.size()},
              {"warmup_transitions", timer.warmup},
              {"threads", threads},
              {"environment", tuning_environment()},
              {"kernel_path", kernel_path()}};
  // The floor: the update's encoder matmuls, each shape timed alone by the best implementation
  // (docs/agents.md, "The floor"); the ratio is the mean update against it.
  if (!census.empty()) {
    json floor = census.floor(static_cast<int>(times.size()));
    if (floor["floor_ms"].get<double>() > 0) {
      out["ratio_to_floor"] = mean / floor["floor_ms"].get<double>();
      out["ratio_to_floor_median"] = median / floor["floor_ms"].get<double>();
    }
    out["floor"] = floor;
  }
  return out;
}

json bench_prior(PluginRegistry& registry, const json& env_block, const json& prior_block,
                 const std::string& demos, long frames, long length, std::uint64_t seed, int threads) {
  NullLog log;
  const Context ctx = bench_context(registry, log, seed, threads);
  auto env = registry.create_as<Environment>(ComponentKind::environment, env_block, ctx);
  fs::path dir = fs::temp_directory_path() / ("priorlab-bench-prior-" + std::to_string(::getpid()));
  json out;
  try {
    fs::create_directories(dir);
    std::string file = demos;
    if (file.empty()) {
      // What a frame shows does not change what fitting on it costs: random driving stands in
      // for the demonstrations (by default about as many frames as the paper's 40).
      file = (dir / "demos.h5").string();
      write_random_demos(*env, ctx, file, 0, length, frames);
    }
    // What the prior declares a quick fit to be, under what the command line says.
    const LoadedComponent* component =
        registry.find(ComponentKind::prior, prior_block.value("name", std::string()));
    json block =
        component ? component->schema.document().value("x-priorlab-bench", json::object()) : json::object();
    deep_merge(block, prior_block);
    auto [prior, completed] = make_prior(registry, block, ctx, env->spec(), dir / "prior");
    const double start = monotonic_seconds();
    PriorFitReport report = prior->fit(file, (dir / "prior").string());
    const double seconds = monotonic_seconds() - start;
    // Its time per unit of work in the units the prior reports (the ensemble: members x epochs),
    // so that the host reads none of the prior's own keys.
    auto reported = [&](const char* key) {
      return report.final.count(key) ? json(report.final.at(key)) : json(nullptr);
    };
    const json units = reported("member_epochs");
    out = {
        {"prior", completed.value("name", std::string())},
        {"member_epochs", units},
        {"frames", report.final.count("train_frames") ? report.final.at("train_frames") : 0.0},
        {"heldout_frames", report.final.count("heldout_frames") ? report.final.at("heldout_frames") : 0.0},
        {"fit_s", seconds},
        {"seconds_per_epoch_member", units.is_number() ? json(seconds / units.get<double>()) : json(nullptr)},
        {"threads", threads},
        {"environment", tuning_environment()},
        {"kernel_path", kernel_path()}};
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  fs::remove_all(dir);
  env->close();
  return out;
}

}  // namespace priorlab
