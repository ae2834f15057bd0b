#include "stage.h"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>

#include <unistd.h>

#include "records.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {
std::atomic<int> g_stop{0};
extern "C" void on_stop_signal(int) {
  int level = g_stop.load();
  g_stop.store(level < 2 ? level + 1 : 2);
}
}  // namespace

int stop_level() { return g_stop.load(); }

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

double monotonic_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void StageLog::write(LogLevel level, const std::string& source, const std::string& message) {
  const char* tag = "info";
  if (level == LogLevel::warning) {
    tag = "warning";
    ++warnings_;
  } else if (level == LogLevel::error) {
    tag = "error";
    ++errors_;
  } else if (level == LogLevel::debug) {
    tag = "debug";
  }
  std::fprintf(stderr, "%s %s [%s] %s\n", now_iso8601().c_str(), tag, source.c_str(), message.c_str());
  std::fflush(stderr);
}

Context StageRun::context(std::uint64_t stream) const {
  Context c;
  c.seed = mix_seed(run.at("seed").get<std::uint64_t>(), stream);
  c.threads = threads;
  c.device = run.at("device").get<std::string>();
  c.work_dir = dir;
  c.log = const_cast<StageLog*>(&log);
  c.factory = const_cast<PluginRegistry*>(&registry);
  return c;
}

std::uint64_t prior_fit_seed(const json& prior_block) {
  return mix_seed(prior_block.is_object() ? prior_block.value("seed", std::uint64_t{0}) : 0, seeds::prior);
}

json prior_plugin_block(const json& prior_block) {
  json block = prior_block;
  if (block.is_object()) block.erase("seed");
  return block;
}

std::shared_ptr<Prior> load_run_prior(PluginRegistry& registry, const json& stage_spec, const EnvSpec* env_spec,
                                      Context c) {
  const std::string prior_dir = stage_spec.value("inputs", json::object()).value("prior", std::string());
  if (prior_dir.empty()) return nullptr;
  const json& run = stage_spec.at("run");
  c.seed = prior_fit_seed(run.at("prior"));  // as when it was fitted
  c.work_dir = prior_dir;
  c.env_spec = env_spec;
  auto prior = registry.create_as<Prior>(ComponentKind::prior, prior_plugin_block(run.at("prior")), c);
  prior->load((fs::path(prior_dir) / "prior").string());
  return prior;
}

std::string run_demonstrations_file(const json& stage_spec) {
  const std::string demos_dir = stage_spec.value("inputs", json::object()).value("demos", std::string());
  return demos_dir.empty() ? "" : (fs::path(demos_dir) / "demos.h5").string();
}

std::shared_ptr<Agent> assemble_run_agent(PluginRegistry& registry, const json& stage_spec, const EnvSpec& env_spec,
                                          Context c) {
  const json& run = stage_spec.at("run");
  c.seed = mix_seed(run.at("seed").get<std::uint64_t>(), seeds::agent);
  c.env_spec = &env_spec;
  c.prior = load_run_prior(registry, stage_spec, &env_spec, c);
  c.demonstrations = run_demonstrations_file(stage_spec);
  return registry.create_as<Agent>(ComponentKind::agent, run["train"]["agent"], c);
}

std::shared_ptr<Agent> StageRun::make_agent(const EnvSpec& env_spec) {
  return assemble_run_agent(registry, spec, env_spec, context(seeds::agent));
}

std::string StageRun::demonstrations_file() const { return run_demonstrations_file(spec); }

void StageRun::status(const json& fields) {
  json base = spec.value("provenance", json::object());
  base["seed"] = run.at("seed");
  update_stage_status(dir, spec["kind"].get<std::string>(), fields, base);
}

ProgressFile::ProgressFile(std::string dir, std::string kind, long total)
    : path_((fs::path(dir) / "progress.json").string()),
      kind_(std::move(kind)),
      total_(total),
      started_(monotonic_seconds()) {
  last_log_ = started_;
}

void ProgressFile::update(long done, const json& extra, bool force) {
  double now = monotonic_seconds();
  if (start_done_ < 0) start_done_ = done;
  if (!force && now - last_write_ < 1.0) return;
  last_write_ = now;
  double elapsed = now - started_;
  double rate = elapsed > 0 ? (done - start_done_) / elapsed : 0.0;
  double eta = rate > 0 ? (total_ - done) / rate : -1.0;
  json p = {{"kind", kind_}, {"done", done}, {"total", total_}, {"per_s", rate}, {"eta_s", eta}};
  for (auto it = extra.begin(); it != extra.end(); ++it) p[it.key()] = it.value();
  try {
    write_json_file(path_, p, -1);
  } catch (const UserError&) {
  }
  // A plain line in the log every 30 s, for people reading log.txt or a batch system's output.
  if (force || now - last_log_ >= 30.0) {
    last_log_ = now;
    std::fprintf(stderr, "%s progress %s %ld/%ld (%.1f/s, eta %.0f s) %s\n", now_iso8601().c_str(),
                 kind_.c_str(), done, total_, rate, eta, extra.dump().c_str());
    std::fflush(stderr);
  }
}

int run_stage_file(const std::string& spec_file) {
  StageRun stage;
  std::string kind = "unknown";
  try {
    stage.spec = read_json_file(spec_file);
    kind = stage.spec.at("kind").get<std::string>();
    stage.run = stage.spec.at("run");
    stage.dir = stage.spec.at("dir").get<std::string>();
    stage.threads = std::max(1, stage.spec.value("threads", 1));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "priorlab: %s: not a stage spec: %s\n", spec_file.c_str(), e.what());
    return kStageFailed;
  }
  install_stop_handlers();
  try {
    fs::create_directories(stage.dir);
    stage.status({{"status", "running"}, {"key", stage.spec["key"]}, {"pid", ::getpid()},
                  {"started", now_iso8601()}, {"threads", stage.threads}, {"error", nullptr}});
    std::vector<std::string> paths = PluginRegistry::default_search_paths();
    for (const auto& p : stage.spec.value("plugin_paths", json::array())) paths.push_back(p);
    stage.registry.load_directories(paths);
    for (const auto& e : stage.registry.errors()) stage.log.write(LogLevel::warning, "plugins", e);
    json plugins = json::object();
    for (const auto* c : stage.registry.components())
      plugins[std::string(to_string(c->kind)) + "/" + c->name] = c->library + " " + c->library_version;
    stage.status({{"plugins", plugins}});
    stage.log.info("stage", kind + " " + stage.spec["key"].get<std::string>() + " in " + stage.dir);
    int code = kStageFailed;
    if (kind == "train") code = run_train_stage(stage);
    else if (kind == "eval") code = run_eval_stage(stage);
    else if (kind == "demos") code = run_demos_stage(stage);
    else if (kind == "prior") code = run_prior_stage(stage);
    else throw UserError("unknown stage kind '" + kind + "'");
    std::string status = code == kStageOk ? "complete" : code == kStageInterrupted ? "interrupted" : "failed";
    stage.status({{"status", status}, {"ended", now_iso8601()}});
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s error [%s] %s\n", now_iso8601().c_str(), kind.c_str(), e.what());
    try {
      stage.status({{"status", "failed"}, {"ended", now_iso8601()}, {"error", e.what()}});
    } catch (...) {
    }
    return kStageFailed;
  }
}

}  // namespace priorlab
