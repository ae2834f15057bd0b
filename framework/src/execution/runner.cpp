#include "execution/runner.h"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/kernels.h"
#include "execution/folder_lock.h"
#include "execution/progress.h"
#include "records/ledger.h"
#include "records/records.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

int threads_per_job(int requested, int jobs, int cores) {
  if (requested > 0) return requested;
  if (cores <= 0) cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores / std::max(1, jobs));
}

int default_jobs(std::size_t runs, int cores) {
  if (cores <= 0) cores = static_cast<int>(std::thread::hardware_concurrency());
  return runs > 1 ? std::max(1, cores) : 1;
}

json stage_spec(const Plan& plan, const Manifest& manifest, int index, int threads) {
  const Stage& s = plan.stages[index];
  const RunSpec& run = plan.runs[s.runs.front()];
  json inputs = json::object();
  for (int i : s.inputs) inputs[to_string(plan.stages[i].kind)] = plan.stages[i].dir;
  // A stage that reads demonstrations from an existing file gets the file's own folder.
  json spec = {{"kind", to_string(s.kind)},
               {"key", s.key},
               {"dir", s.dir},
               {"run", run.config},
               {"inputs", inputs},
               {"threads", threads},
               {"plugin_paths", manifest.plugin_paths},
               {"manifest", fs::absolute(manifest.file).string()},
               {"provenance", provenance_base()}};
  spec["provenance"]["manifest"] = fs::absolute(manifest.file).string();
  spec["provenance"]["run_label"] = run.label;
  return spec;
}

namespace {

struct Running {
  pid_t pid;
  int stage;
  int reason_fd;  // read end of the stage's reason pipe (-1: none)
};

// What a failed stage said on its reason pipe (kStageReasonFd): the one line it could not write
// to its provenance or log, e.g. on a full disk. Empty when it said nothing.
std::string read_reason(int fd) {
  if (fd < 0) return "";
  std::string text;
  char buf[1024];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  while (!text.empty() && text.back() == '\n') text.pop_back();
  // The first line is the cause; a later one (a crash on the way out) is what followed it.
  const auto first = text.find('\n');
  if (first == std::string::npos) return text;
  return text.substr(0, first) + "; then " + text.substr(text.rfind('\n') + 1);
}

std::string stage_label(const Plan& plan, int index) {
  const Stage& s = plan.stages[index];
  std::string label = to_string(s.kind);
  if (s.kind == StageKind::train || s.kind == StageKind::eval) {
    const std::string& run_label = plan.runs[s.runs.front()].label;
    label += " " + (run_label.empty() ? std::string("run") : run_label);
  } else {
    label += " " + s.key.substr(0, 8);
  }
  return label;
}

pid_t launch(const std::string& executable, const std::string& spec_file, const std::string& log_file,
             int threads, int* reason_fd) {
  int fds[2] = {-1, -1};
  if (::pipe2(fds, O_CLOEXEC) != 0) fds[0] = fds[1] = -1;
  pid_t pid = ::fork();
  if (pid != 0) {
    if (fds[1] >= 0) ::close(fds[1]);
    *reason_fd = pid > 0 ? fds[0] : (fds[0] >= 0 ? (::close(fds[0]), -1) : -1);
    return pid;
  }
  // The reason pipe: where the stage says why it failed when it cannot write it down.
  if (fds[1] >= 0) {
    ::dup2(fds[1], kStageReasonFd);
    ::setenv("PRIORLAB_REASON_FD", std::to_string(kStageReasonFd).c_str(), 1);
  }
  // The child: its own process group, so a terminal's Ctrl-C reaches only the runner, which
  // forwards it once per press; and a signal when the runner dies, so it checkpoints then.
  ::setpgid(0, 0);
  ::prctl(PR_SET_PDEATHSIG, SIGINT);
  // A stop that comes before the stage has set up its signal thread (while it starts) waits,
  // blocked, and is counted then, instead of killing it before it can checkpoint.
  sigset_t stops;
  sigemptyset(&stops);
  sigaddset(&stops, SIGINT);
  sigaddset(&stops, SIGTERM);
  ::sigprocmask(SIG_BLOCK, &stops, nullptr);
  int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
  }
  int devnull = ::open("/dev/null", O_RDONLY);
  if (devnull >= 0) ::dup2(devnull, 0);
  // BLAS must not start its own threads beside torch's pool (docs/reference/paper.md, LibTorch:
  // several times slower when it does).
  ::setenv("OPENBLAS_NUM_THREADS", "1", 1);
  ::setenv("OMP_NUM_THREADS", std::to_string(threads).c_str(), 1);
  ::setenv("MKL_NUM_THREADS", "1", 1);
  ::execl(executable.c_str(), executable.c_str(), "_stage", "--spec", spec_file.c_str(),
          static_cast<char*>(nullptr));
  std::fprintf(stderr, "priorlab: cannot start %s\n", executable.c_str());
  ::_exit(127);
}

// Records a failure in the stage's provenance; a disk that refuses that too only loses the record
// (the runner still prints the reason).
void record_failure(const Stage& s, const std::string& why) {
  try {
    update_stage_status(s.dir, to_string(s.kind),
                        {{"status", "failed"}, {"ended", now_iso8601()}, {"error", why}});
  } catch (const std::exception&) {
  }
}

// The local pool: the plan's stages as processes, at most `jobs` at a time, each started once its
// inputs are done. One pass of run() starts what is ready, reaps one finished stage or shows the
// running ones' progress, until nothing is left to start (or a stop was asked for).
class LocalRunner {
 public:
  LocalRunner(Plan& plan, const Manifest& manifest, const RunOptions& options, int threads)
      : plan_(plan),
        manifest_(manifest),
        options_(options),
        threads_(threads),
        state_(plan.stages.size(), St::pending),
        retry_at_(plan.stages.size(), 0.0),
        display_(options.quiet) {
    for (std::size_t i = 0; i < plan.stages.size(); ++i)
      if (plan.stages[i].state == StageState::cached || plan.stages[i].state == StageState::recorded)
        state_[i] = St::done;
  }

  int run() {
    announce();
    install_stop_handlers();
    while (true) {
      const int level = stop_level();
      forward_stops(level);
      if (level == 0) start_ready();
      if (running_.empty() && (level > 0 || !any_pending())) break;
      int status = 0;
      pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid > 0) {
        reap(pid, status);
        continue;
      }
      show_progress();
      if (level == 0) watch();
      ::usleep(200 * 1000);
    }
    display_.finish();
    refresh_states(plan_);
    std::string plan_failure;
    try {
      write_plan(plan_);
    } catch (const std::exception& e) {
      // Every stage has ended already; only the plan's summary is missing (a full disk): it goes
      // to stderr whole, so that nothing the runner knew is lost.
      std::fprintf(stderr, "priorlab: %s; the plan follows\n%s\n", e.what(), plan_.to_json().dump(1).c_str());
      any_failed_ = true;
      if (first_failure_.empty()) plan_failure = e.what();
    }
    if (!first_failure_.empty())
      std::fprintf(stderr, "priorlab: %d stage(s) failed; the first: %s\n", failed_count_,
                   first_failure_.c_str());
    else if (!plan_failure.empty())
      std::fprintf(stderr, "priorlab: the stages ended, but the plan could not be saved: %s\n",
                   plan_failure.c_str());
    if (interrupted_ || stop_level() > 0) return kStageInterrupted;
    return any_failed_ ? 1 : 0;
  }

 private:
  enum class St { pending, running, done, failed, skipped, stopped };

  // The caller's watcher (a search's pruner), about once a second: what it names is stopped for good.
  void watch() {
    if (!options_.watch || monotonic_seconds() < next_watch_) return;
    next_watch_ = monotonic_seconds() + 1.0;
    std::vector<int> running;
    for (const auto& r : running_) running.push_back(r.stage);
    for (int i : options_.watch(running)) {
      if (i < 0 || static_cast<std::size_t>(i) >= state_.size()) continue;
      if (state_[i] == St::pending) {
        state_[i] = St::stopped;
        display_.message("not starting " + stage_label(plan_, i) + ": stopped by the search (pruned)");
      } else if (state_[i] == St::running && !stop_asked_.count(i)) {
        stop_asked_.insert(i);
        for (const auto& r : running_)
          if (r.stage == i) ::kill(r.pid, SIGINT);
        display_.message("stopping " + stage_label(plan_, i) + ": the search pruned it");
      }
    }
  }

  // The plan in one line, and the settings that a person would want to know are ignored.
  void announce() {
    // A run's encoder backend and byte patches are its manifest's (config.json records them), so
    // the environment variables that could also choose them are kept from the stages.
    for (const char* name : {"PRIORLAB_ENCODER_BACKEND", "PRIORLAB_BYTE_PATCHES"})
      if (const char* v = std::getenv(name); v && *v)
        std::fprintf(
            stderr, "priorlab: warning: %s=%s is ignored by runs: set the manifest's %s (or --set) instead\n",
            name, v, std::string(name) == "PRIORLAB_ENCODER_BACKEND" ? "encoder_backend" : "byte_patches");
    int cached = 0, recorded = 0;
    for (const auto& s : plan_.stages) {
      cached += s.state == StageState::cached;
      recorded += s.state == StageState::recorded;
    }
    display_.message("priorlab: " + std::to_string(plan_.runs.size()) + " run(s), " +
                     std::to_string(plan_.stages.size()) + " stage(s), " + std::to_string(cached) +
                     " cached" +
                     (recorded > 0 ? ", " + std::to_string(recorded) + " in the ledger" : std::string()) +
                     "; " + std::to_string(options_.jobs) + " job(s) x " + std::to_string(threads_) +
                     " thread(s); output in " + plan_.out_dir);
    if (!manifest_.runs.empty() && compute_settings_of(manifest_.runs[0].config).portable() && threads_ > 1)
      std::fprintf(stderr,
                   "priorlab: note: portable kernels compute on one thread a stage: --jobs %d would keep the "
                   "cores busy\n",
                   options_.jobs * threads_);
  }

  // Each new Ctrl-C goes to the stage processes (they live in their own groups).
  void forward_stops(int level) {
    while (forwarded_ < level) {
      ++forwarded_;
      for (const auto& r : running_)
        // A stage the watcher stopped has had its one signal; a second would stop it at once.
        if (forwarded_ > 1 || !stop_asked_.count(r.stage)) ::kill(r.pid, SIGINT);
      display_.message(forwarded_ == 1 ? "priorlab: stopping: running stages finish their episode and "
                                         "checkpoint (Ctrl-C again to stop at once)"
                                       : "priorlab: stopping at once");
    }
  }

  bool any_pending() const {
    for (auto s : state_)
      if (s == St::pending) return true;
    return false;
  }

  // Starts every pending stage whose inputs are done, up to `jobs` running; skips those whose
  // inputs failed.
  void start_ready() {
    for (std::size_t i = 0; i < plan_.stages.size(); ++i) {
      if (state_[i] != St::pending || static_cast<int>(running_.size()) >= options_.jobs) continue;
      bool ready = true, blocked = false;
      for (int in : plan_.stages[i].inputs) {
        if (state_[in] == St::failed || state_[in] == St::skipped) blocked = true;
        if (state_[in] != St::done) ready = false;
      }
      bool stopped = false;
      for (int in : plan_.stages[i].inputs) stopped |= state_[in] == St::stopped;
      if (blocked || stopped) {
        state_[i] = stopped ? St::stopped : St::skipped;
        display_.message(
            "skipped " + stage_label(plan_, static_cast<int>(i)) +
            (stopped ? ": an input stage was stopped by the search" : ": an input stage failed"));
        continue;
      }
      if (!ready || monotonic_seconds() < retry_at_[i]) continue;
      start(static_cast<int>(i));
    }
  }

  void start(int i) {
    const Stage& s = plan_.stages[i];
    if (stage_finished(s)) {  // another runner sharing its folder finished it since the plan was made
      state_[i] = St::done;
      display_.message("finished " + stage_label(plan_, i) + " (computed by another runner)");
      return;
    }
    std::string spec_file =
        (fs::path(s.dir) / (std::string("stage-") + to_string(s.kind) + ".json")).string();
    try {
      fs::create_directories(s.dir);
      write_json_file(spec_file, stage_spec(plan_, manifest_, i, threads_));
    } catch (const std::exception& e) {
      // A disk that refuses the stage's folder or spec: the stage fails before it starts.
      fail(i, "not started: " + error_text(e));
      return;
    }
    int reason_fd = -1;
    pid_t pid =
        launch(options_.executable, spec_file, (fs::path(s.dir) / "log.txt").string(), threads_, &reason_fd);
    if (pid < 0) {
      fail(i, "not started: cannot start " + options_.executable + ": " + std::strerror(errno));
      return;
    }
    running_.push_back({pid, i, reason_fd});
    state_[i] = St::running;
    display_.message("started " + stage_label(plan_, i) +
                     (s.state == StageState::partial ? " (resuming from its checkpoint)" : "") + " -> " +
                     s.dir);
  }

  // A stage process ended: done, busy elsewhere (tried again later), interrupted or failed.
  void reap(pid_t pid, int status) {
    auto it = std::find_if(running_.begin(), running_.end(), [&](const Running& r) { return r.pid == pid; });
    if (it == running_.end()) return;
    const int i = it->stage;
    const std::string reason = read_reason(it->reason_fd);
    running_.erase(it);
    const Stage& s = plan_.stages[i];
    const std::string label = stage_label(plan_, i);
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == kStageOk && stage_finished(s);
    std::string drift;
    if (ok) {
      try {
        drift = ledger_check_regenerated(plan_.ledger_dir, s);
      } catch (const std::exception& e) {
        drift = e.what();
      }
    }
    if (!drift.empty()) {
      // Regenerated demonstrations or a prior that differ from what the ledger's runs read.
      record_failure(s, drift);
      fail(i, drift);
    } else if (ok) {
      state_[i] = St::done;
      display_.message("finished " + label);
    } else if (WIFEXITED(status) && WEXITSTATUS(status) == kStageBusy) {
      if (retry_at_[i] == 0) display_.message("waiting for " + label + ": another runner is computing it");
      state_[i] = St::pending;
      retry_at_[i] = monotonic_seconds() + 2.0;
    } else if (WIFEXITED(status) && WEXITSTATUS(status) == kStageInterrupted && stop_asked_.count(i)) {
      state_[i] = St::stopped;  // at the watcher's word: done with, not to be resumed by this runner
      display_.message("stopped " + label + " (pruned; its checkpoint is kept)");
    } else if (WIFEXITED(status) && WEXITSTATUS(status) == kStageInterrupted) {
      state_[i] = St::pending;
      interrupted_ = true;
      display_.message("interrupted " + label + " (rerun to resume)");
    } else {
      fail(i, failure_of(s, status, reason), " (log: " + s.dir + "/log.txt)");
    }
  }

  // A stage failed: said at once, and the first failure's cause kept for the last line, where a
  // later consequence (a plan.json the full disk refuses too) would otherwise have the last word.
  void fail(std::size_t i, const std::string& why, const std::string& where = "") {
    state_[i] = St::failed;
    any_failed_ = true;
    ++failed_count_;
    const std::string line = stage_label(plan_, i) + ": " + why;
    if (first_failure_.empty()) first_failure_ = line;
    display_.message("FAILED " + line + where);
  }

  // Why a stage failed: what it recorded itself, else what its exit says (then recorded by the
  // runner for it, if the disk lets it: a stage that died without a word, or on a full disk).
  static std::string failure_of(const Stage& s, int status, const std::string& reason) {
    std::string why = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) +
                                                (reason.empty() ? std::string() : ": " + reason)
                      : !reason.empty() ? reason
                                        : "exit code " + std::to_string(WEXITSTATUS(status));
    std::string error = why;
    try {
      json st = read_stage_status(s.dir, to_string(s.kind));
      if (st.value("status", std::string()) == "failed" && st["error"].is_string())
        error = st["error"].get<std::string>();
      else
        record_failure(s, why);
    } catch (const std::exception&) {
    }
    return error;
  }

  void show_progress() {
    std::vector<ProgressLine> lines;
    for (const auto& r : running_)
      lines.push_back(
          {stage_label(plan_, r.stage), (fs::path(plan_.stages[r.stage].dir) / "progress.json").string()});
    display_.update(lines);
  }

  Plan& plan_;
  const Manifest& manifest_;
  const RunOptions& options_;
  const int threads_;
  std::vector<St> state_;
  std::vector<double> retry_at_;  // a stage another process is computing (kStageBusy) is retried then
  ProgressDisplay display_;
  std::vector<Running> running_;
  int forwarded_ = 0;
  std::set<int> stop_asked_;  // stages the watcher stopped
  double next_watch_ = 0;
  bool any_failed_ = false, interrupted_ = false;
  int failed_count_ = 0;
  std::string first_failure_;  // "LABEL: why" of the first stage that failed
};

}  // namespace

int run_plan(Plan& plan, const Manifest& manifest, const RunOptions& given) {
  RunOptions options = given;
  if (options.jobs <= 0) options.jobs = default_jobs(plan.runs.size(), options.cores);
  // One runner per output folder (a second one would start the same stages again).
  std::unique_ptr<FolderLock> lock;
  if (!options.holds_folder_lock)
    lock = FolderLock::acquire(plan.out_dir, ".priorlab-run.lock",
                               "priorlab run " + fs::path(manifest.file).filename().string());
  if (options.backend == "slurm") return submit_slurm(plan, manifest, options);
  write_plan(plan);
  const int threads = threads_per_job(manifest.runs.empty() ? 0 : manifest.runs[0].config.value("threads", 0),
                                      options.jobs, options.cores);
  return LocalRunner(plan, manifest, options, threads).run();
}

}  // namespace priorlab
