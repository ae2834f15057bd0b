#include "stages/stage.h"

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <filesystem>
#include <functional>
#include <iostream>
#include <mutex>
#include <thread>

#include <cstring>

#include <dlfcn.h>
#include <execinfo.h>
#include <pthread.h>
#include <unistd.h>

#include "core/kernels.h"
#include "execution/folder_lock.h"
#include "priorlab/episode.h"
#include "records/checksums.h"
#include "records/records.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {
std::atomic<int> g_stop{0};
extern "C" void on_stop_signal(int) {
  int level = g_stop.load();
  g_stop.store(level < 2 ? level + 1 : 2);
}
// A crash (SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT) inside a plugin is reported naming the
// plugin library the faulting code belongs to: the handler walks the stack, finds the first
// frame in one of the loaded plugin libraries, writes one line to the log and the reason pipe,
// then dies of the same signal. Only fixed buffers are touched here: no allocation.
struct CrashLibrary {
  char file[512];
  char name[128];
};
CrashLibrary g_crash_libraries[64];
std::atomic<int> g_crash_library_count{0};

// Writes a line to the runner's reason pipe (PRIORLAB_REASON_FD, set by the local runner), if
// any: best effort, the runner falls back to the exit code. Safe in the crash handler (write).
void write_reason(const char* text, std::size_t n) {
  if (const char* fd = std::getenv("PRIORLAB_REASON_FD")) {
    ssize_t w = ::write(std::atoi(fd), text, n);
    (void)w;
  }
}

void crash_write(const char* text) {
  std::size_t n = std::strlen(text);
  ssize_t w = ::write(2, text, n);
  (void)w;
  write_reason(text, n);
}

// The first plugin library on the current stack, or null (no allocation: a crash handler calls it).
const char* plugin_on_stack() {
  void* frames[64];
  int depth = ::backtrace(frames, 64);
  const char* library = nullptr;
  for (int f = 0; f < depth && library == nullptr; ++f) {
    Dl_info info;
    if (::dladdr(frames[f], &info) == 0 || info.dli_fname == nullptr) continue;
    for (int i = 0; i < g_crash_library_count.load(); ++i)
      if (std::strcmp(info.dli_fname, g_crash_libraries[i].file) == 0) library = g_crash_libraries[i].name;
  }
  return library;
}

extern "C" void on_crash_signal(int signal) {
  const char* library = plugin_on_stack();
  char line[1024];
  std::snprintf(line, sizeof line, "crashed with signal %d (%s) in %s\n", signal, strsignal(signal),
                library ? library : "priorlab or a library it uses (no plugin on the stack)");
  crash_write(line);
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

void install_crash_handlers(const PluginRegistry& registry) {
  int n = 0;
  for (const auto* c : registry.components()) {
    bool seen = false;
    for (int i = 0; i < n; ++i) seen = seen || c->file == g_crash_libraries[i].file;
    if (seen || n >= 64) continue;
    std::snprintf(g_crash_libraries[n].file, sizeof g_crash_libraries[n].file, "%s", c->file.c_str());
    std::snprintf(g_crash_libraries[n].name, sizeof g_crash_libraries[n].name, "plugin library '%s' (%s)",
                  c->library.c_str(), fs::path(c->file).filename().c_str());
    ++n;
  }
  g_crash_library_count.store(n);
  void* warm[1];
  ::backtrace(warm, 1);  // loads libgcc's unwinder now, not inside the handler
  for (int signal : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(signal, on_crash_signal);
}

// What the stage does with a fault it cannot return from (set by run_stage_file), and how the
// running stage words where it was (set by the train stage: its step and kept checkpoint).
std::function<void(const std::string&)> g_fail_stage;
std::function<std::string(const std::string&)> g_fault_context;

// An exception thrown where nothing can catch it — out of a destructor, a noexcept function or a
// thread (LibTorch's file writer throws from its destructor on a full disk) — would end the
// stage in std::terminate, an abort and a stack trace. It is reported instead as the error it
// is, with the plugin library on the stack, in the stage's one line, and the stage fails.
[[noreturn]] void on_terminate() {
  std::string what = "std::terminate was called without an exception";
  if (std::exception_ptr e = std::current_exception()) {
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& x) {
      what = x.what();
    } catch (...) {
      what = "an exception that is not a std::exception";
    }
  }
  const char* library = plugin_on_stack();
  std::string why = what +
                    " (thrown where nothing catches it: a destructor, a noexcept function or a thread, in " +
                    (library ? library : "priorlab or a library it uses") + ")";
  try {
    if (g_fault_context) why = g_fault_context(why);
    if (g_fail_stage) g_fail_stage(why);
  } catch (...) {
  }
  std::_Exit(kStageFailed);
}

}  // namespace

void set_fault_context(std::function<std::string(const std::string&)> context) {
  g_fault_context = std::move(context);
}

int stop_level() { return g_stop.load(); }

void install_stop_handlers(bool on_own_thread) {
  // In a stage, SIGINT and SIGTERM are taken by a thread of their own, waiting for them
  // (sigwait), while the other threads (this one, and every thread it starts from now on) block
  // them. A stop signal delivered to the training thread instead ran its handler on that thread's
  // stack and interrupted its system calls: 3 of 10 stages stopped shortly after resuming died of
  // a corrupted heap ("free(): invalid size", "corrupted size vs. prev_size", a segmentation
  // fault in the next allocation; docs/testing.md, "Stop signals"). A signal that arrives before
  // the thread is there stays pending and is counted by it. The handler stays for a thread
  // started before this call, where the kernel may still deliver one: it only counts.
  static std::once_flag once;
  std::call_once(once, [on_own_thread] {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = on_own_thread ? SA_RESTART : 0;
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    if (!on_own_thread) return;
    sigset_t stops;
    sigemptyset(&stops);
    sigaddset(&stops, SIGINT);
    sigaddset(&stops, SIGTERM);
    ::pthread_sigmask(SIG_BLOCK, &stops, nullptr);
    std::thread([stops] {
      while (true) {
        int signal = 0;
        if (::sigwait(&stops, &signal) == 0) on_stop_signal(signal);
      }
    }).detach();
  });
  // Past a file-size limit (RLIMIT_FSIZE) a write fails with EFBIG, which the writers report
  // naming the file, instead of the signal killing the process without a word.
  std::signal(SIGXFSZ, SIG_IGN);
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

std::uint64_t prior_block_seed(const json& prior_block) {
  return prior_block.is_object() ? prior_block.value("seed", std::uint64_t{0}) : 0;
}

std::uint64_t prior_fit_seed(const json& prior_block) {
  return mix_seed(prior_block_seed(prior_block), seeds::prior);
}

json prior_plugin_block(const json& prior_block) {
  json block = prior_block;
  if (block.is_object()) block.erase("seed");
  return block;
}

namespace {

// The run's prior as agents see it: every answer is checked, so a prior that answers NaN, an
// infinity or a std that is not positive stops the run at the query, naming the prior, instead
// of turning into a NaN loss many updates later (or into nothing, if a loss clips it away).
class CheckedPrior : public Prior {
 public:
  CheckedPrior(std::shared_ptr<Prior> inner, std::string name, int action_dim)
      : inner_(std::move(inner)), name_(std::move(name)), dim_(action_dim) {}
  PriorFitReport fit(const std::string& demonstrations, const std::string& work_dir) override {
    return inner_->fit(demonstrations, work_dir);
  }
  void query(const void* obs, int n, float* mean, float* std) const override {
    inner_->query(obs, n, mean, std);
    const std::size_t count = static_cast<std::size_t>(n) * static_cast<std::size_t>(dim_);
    for (std::size_t i = 0; i < count; ++i) {
      if (!std::isfinite(mean[i]) || !std::isfinite(std[i]) || !(std[i] > 0.0f))
        throw NonFiniteError("prior '" + name_ + "' answered mean " + describe(mean[i]) + ", std " +
                             describe(std[i]) + " for action[" + std::to_string(i % dim_) +
                             "] of observation " + std::to_string(i / dim_) + " of " + std::to_string(n));
    }
  }
  void save(const std::string& dir) const override { inner_->save(dir); }
  void load(const std::string& dir) override { inner_->load(dir); }

 private:
  static std::string describe(float v) { return std::isfinite(v) ? std::to_string(v) : non_finite_name(v); }
  std::shared_ptr<Prior> inner_;
  std::string name_;
  int dim_;
};

}  // namespace

std::shared_ptr<Prior> load_run_prior(PluginRegistry& registry, const json& stage_spec,
                                      const EnvSpec* env_spec, Context c) {
  const std::string prior_dir = stage_spec.value("inputs", json::object()).value("prior", std::string());
  if (prior_dir.empty()) return nullptr;
  const json& run = stage_spec.at("run");
  c.seed = prior_fit_seed(run.at("prior"));  // as when it was fitted
  c.work_dir = prior_dir;
  c.env_spec = env_spec;
  auto prior = registry.create_as<Prior>(ComponentKind::prior, prior_plugin_block(run.at("prior")), c);
  verify_checksums(prior_dir, "prior");
  prior->load((fs::path(prior_dir) / "prior").string());
  if (env_spec == nullptr) return prior;
  const json& block = run.at("prior");
  const std::string name =
      block.is_string() ? block.get<std::string>() : block.value("name", std::string("?"));
  return std::make_shared<CheckedPrior>(std::move(prior), name, env_spec->action_dim);
}

std::string run_demonstrations_file(const json& stage_spec) {
  const std::string demos_dir = stage_spec.value("inputs", json::object()).value("demos", std::string());
  if (demos_dir.empty()) return "";
  verify_checksums(demos_dir, "demonstration file");
  return (fs::path(demos_dir) / "demos.h5").string();
}

std::shared_ptr<Agent> assemble_run_agent(PluginRegistry& registry, const json& stage_spec,
                                          const EnvSpec& env_spec, Context c) {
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

namespace {

// One process per stage folder: the lock dies with its holder, so no crash leaves it stuck.
// Null, with *code kStageBusy, when another process holds it or has completed the stage since
// the runner looked. A lock that cannot be taken (its file refused by the disk) throws.
std::unique_ptr<FolderLock> lock_stage(const StageRun& stage, const std::string& kind, int* code) {
  std::string holder;
  auto lock = FolderLock::try_acquire(
      stage.dir, ".lock-" + kind, "stage " + kind + " " + stage.spec.value("key", std::string()), &holder);
  if (!lock) {
    std::fprintf(stderr, "%s info [stage] %s: %s is computing this stage; not computing it twice\n",
                 now_iso8601().c_str(), stage.dir.c_str(), holder.c_str());
    *code = kStageBusy;
    return nullptr;
  }
  if (stage_status_complete(read_stage_status(stage.dir, kind), stage.spec.value("key", std::string()))) {
    std::fprintf(stderr, "%s info [stage] %s: this stage was completed by another process\n",
                 now_iso8601().c_str(), stage.dir.c_str());
    *code = kStageBusy;
    return nullptr;
  }
  return lock;
}

// The plugins the stage's components come from (the default paths and the manifest's), and
// the crash handlers that name them; the stage's status records them with its kernels.
void load_stage_plugins(StageRun& stage, const ComputeSettings& compute) {
  std::vector<std::string> paths = PluginRegistry::default_search_paths();
  for (const auto& p : stage.spec.value("plugin_paths", json::array())) paths.push_back(p);
  stage.registry.load_directories(paths);
  for (const auto& e : stage.registry.errors()) stage.log.write(LogLevel::warning, "plugins", e);
    // Not under the sanitizers: their own reports say more than this handler would.
#if !defined(__SANITIZE_ADDRESS__)
  install_crash_handlers(stage.registry);
#endif
  json plugins = json::object();
  for (const auto* c : stage.registry.components())
    plugins[std::string(to_string(c->kind)) + "/" + c->name] = c->library + " " + c->library_version;
  stage.status({{"plugins", plugins}, {"kernels", kernel_path()}, {"compute", compute_record(compute)}});
}

}  // namespace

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
  // The run's kernels before anything loads a torch plugin: portable mode may execute this
  // process again (OpenBLAS reads its core type at load), with the same arguments.
  const ComputeSettings compute = compute_settings_of(stage.run);
  try {
    apply_compute_settings(compute);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "priorlab: %s: %s\n", spec_file.c_str(), e.what());
    return kStageFailed;
  }
  // Portable bits are one thread's: on some CPU classes the thread count changes the last bits.
  if (compute.portable()) stage.threads = 1;
  install_stop_handlers(/*on_own_thread=*/true);
  std::unique_ptr<FolderLock> lock;
  auto fail = [&](const std::string& why) {
    std::fprintf(stderr, "%s error [%s] %s\n", now_iso8601().c_str(), kind.c_str(), why.c_str());
    const std::string line = why + "\n";
    write_reason(line.data(), line.size());
    try {
      stage.status({{"status", "failed"}, {"ended", now_iso8601()}, {"error", why}});
    } catch (...) {
      // The status could not be written (a full disk): the runner records the failure itself.
    }
    return kStageFailed;
  };
  g_fail_stage = [&](const std::string& why) { fail(why); };
  std::set_terminate(on_terminate);
  int busy_or_failed = kStageOk;
  try {
    lock = lock_stage(stage, kind, &busy_or_failed);
  } catch (const std::exception& e) {
    return fail(error_text(e));  // said on the reason pipe too: the runner's summary names it
  }
  if (!lock) return busy_or_failed;
  try {
    fs::create_directories(stage.dir);
    stage.status({{"status", "running"},
                  {"key", stage.spec["key"]},
                  {"pid", ::getpid()},
                  {"started", now_iso8601()},
                  {"threads", stage.threads},
                  {"error", nullptr}});
    load_stage_plugins(stage, compute);
    stage.log.info("stage", kind + " " + stage.spec["key"].get<std::string>() + " in " + stage.dir);
    int code = kStageFailed;
    if (kind == "train")
      code = run_train_stage(stage);
    else if (kind == "eval")
      code = run_eval_stage(stage);
    else if (kind == "demos")
      code = run_demos_stage(stage);
    else if (kind == "prior")
      code = run_prior_stage(stage);
    else
      throw UserError("unknown stage kind '" + kind + "'");
    std::string status = code == kStageOk ? "complete" : code == kStageInterrupted ? "interrupted" : "failed";
    stage.status({{"status", status}, {"ended", now_iso8601()}});
    return code;
  } catch (const std::exception& e) {
    return fail(error_text(e));
  } catch (...) {
    // A plugin threw something that is not a std::exception.
    return fail("a component threw a non-standard exception");
  }
}

}  // namespace priorlab
