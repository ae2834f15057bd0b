#include "runner.h"

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <thread>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "ledger.h"
#include "progress.h"
#include "records.h"
#include "stage.h"

namespace priorlab {
namespace fs = std::filesystem;

int threads_per_job(int requested, int jobs, int cores) {
  if (requested > 0) return requested;
  if (cores <= 0) cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores / std::max(1, jobs));
}

json stage_spec(const Plan& plan, const Manifest& manifest, int index, int threads) {
  const Stage& s = plan.stages[index];
  const RunSpec& run = plan.runs[s.runs.front()];
  json inputs = json::object();
  for (int i : s.inputs) inputs[to_string(plan.stages[i].kind)] = plan.stages[i].dir;
  // A stage that reads demonstrations from an existing file gets the file's own folder.
  json spec = {{"kind", to_string(s.kind)}, {"key", s.key}, {"dir", s.dir},
               {"run", run.config}, {"inputs", inputs}, {"threads", threads},
               {"plugin_paths", manifest.plugin_paths}, {"manifest", fs::absolute(manifest.file).string()},
               {"provenance", provenance_base()}};
  spec["provenance"]["manifest"] = fs::absolute(manifest.file).string();
  spec["provenance"]["run_label"] = run.label;
  return spec;
}

namespace {

struct Running {
  pid_t pid;
  int stage;
};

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
             int threads) {
  pid_t pid = ::fork();
  if (pid != 0) return pid;
  // The child: its own process group, so a terminal's Ctrl-C reaches only the runner, which
  // forwards it once per press; and a signal when the runner dies, so it checkpoints then.
  ::setpgid(0, 0);
  ::prctl(PR_SET_PDEATHSIG, SIGINT);
  int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
  }
  int devnull = ::open("/dev/null", O_RDONLY);
  if (devnull >= 0) ::dup2(devnull, 0);
  // BLAS must not start its own threads beside torch's pool (FACTS: 3x slower when it does).
  ::setenv("OPENBLAS_NUM_THREADS", "1", 1);
  ::setenv("OMP_NUM_THREADS", std::to_string(threads).c_str(), 1);
  ::setenv("MKL_NUM_THREADS", "1", 1);
  ::execl(executable.c_str(), executable.c_str(), "_stage", "--spec", spec_file.c_str(),
          static_cast<char*>(nullptr));
  std::fprintf(stderr, "priorlab: cannot start %s\n", executable.c_str());
  ::_exit(127);
}

}  // namespace

int run_plan(Plan& plan, const Manifest& manifest, const RunOptions& options) {
  if (options.backend == "slurm") return submit_slurm(plan, manifest, options);
  write_plan(plan);
  const int threads = threads_per_job(manifest.runs.empty() ? 0 : manifest.runs[0].config.value("threads", 0),
                                      options.jobs, options.cores);
  enum class St { pending, running, done, failed, skipped };
  std::vector<St> state(plan.stages.size(), St::pending);
  for (std::size_t i = 0; i < plan.stages.size(); ++i)
    if (plan.stages[i].state == StageState::cached || plan.stages[i].state == StageState::recorded)
      state[i] = St::done;

  ProgressDisplay display(options.quiet);
  int cached = 0, recorded = 0;
  for (const auto& s : plan.stages) {
    cached += s.state == StageState::cached;
    recorded += s.state == StageState::recorded;
  }
  display.message("priorlab: " + std::to_string(plan.runs.size()) + " run(s), " +
                  std::to_string(plan.stages.size()) + " stage(s), " + std::to_string(cached) +
                  " cached" + (recorded > 0 ? ", " + std::to_string(recorded) + " in the ledger" : std::string()) + "; " + std::to_string(options.jobs) + " job(s) x " + std::to_string(threads) +
                  " thread(s); output in " + plan.out_dir);
  install_stop_handlers();
  int forwarded = 0;
  std::vector<Running> running;
  bool any_failed = false, interrupted = false;
  while (true) {
    // Forward each new Ctrl-C to the stage processes (they live in their own groups).
    int level = stop_level();
    while (forwarded < level) {
      ++forwarded;
      for (const auto& r : running) ::kill(r.pid, SIGINT);
      display.message(forwarded == 1 ? "priorlab: stopping: running stages finish their episode and checkpoint (Ctrl-C again to stop at once)"
                                     : "priorlab: stopping at once");
    }
    // Start what is ready.
    for (std::size_t i = 0; i < plan.stages.size() && level == 0; ++i) {
      if (state[i] != St::pending || static_cast<int>(running.size()) >= options.jobs) continue;
      bool ready = true, blocked = false;
      for (int in : plan.stages[i].inputs) {
        if (state[in] == St::failed || state[in] == St::skipped) blocked = true;
        if (state[in] != St::done) ready = false;
      }
      if (blocked) {
        state[i] = St::skipped;
        display.message("skipped " + stage_label(plan, static_cast<int>(i)) + ": an input stage failed");
        continue;
      }
      if (!ready) continue;
      const Stage& s = plan.stages[i];
      fs::create_directories(s.dir);
      std::string spec_file = (fs::path(s.dir) / (std::string("stage-") + to_string(s.kind) + ".json")).string();
      write_json_file(spec_file, stage_spec(plan, manifest, static_cast<int>(i), threads));
      pid_t pid = launch(options.executable, spec_file, (fs::path(s.dir) / "log.txt").string(), threads);
      if (pid < 0) {
        state[i] = St::failed;
        any_failed = true;
        continue;
      }
      running.push_back({pid, static_cast<int>(i)});
      state[i] = St::running;
      display.message("started " + stage_label(plan, static_cast<int>(i)) +
                      (s.state == StageState::partial ? " (resuming from its checkpoint)" : "") + " -> " + s.dir);
    }
    if (running.empty()) {
      bool pending = false;
      for (auto s : state) pending |= s == St::pending;
      if (!pending || level > 0) break;
    }
    // Reap finished stages.
    int status = 0;
    pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      auto it = std::find_if(running.begin(), running.end(), [&](const Running& r) { return r.pid == pid; });
      if (it == running.end()) continue;
      int i = it->stage;
      running.erase(it);
      const Stage& s = plan.stages[i];
      std::string label = stage_label(plan, i);
      std::string drift;
      if (WIFEXITED(status) && WEXITSTATUS(status) == kStageOk && stage_finished(s)) {
        try {
          drift = ledger_check_regenerated(plan.ledger_dir, s);
        } catch (const std::exception& e) {
          drift = e.what();
        }
      }
      if (!drift.empty()) {
        // Regenerated demonstrations or a prior that differ from what the ledger's runs read.
        state[i] = St::failed;
        any_failed = true;
        update_stage_status(s.dir, to_string(s.kind), {{"status", "failed"}, {"error", drift}});
        display.message("FAILED " + label + ": " + drift);
      } else if (WIFEXITED(status) && WEXITSTATUS(status) == kStageOk && stage_finished(s)) {
        state[i] = St::done;
        display.message("finished " + label);
      } else if (WIFEXITED(status) && WEXITSTATUS(status) == kStageInterrupted) {
        state[i] = St::pending;
        interrupted = true;
        display.message("interrupted " + label + " (rerun to resume)");
      } else {
        state[i] = St::failed;
        any_failed = true;
        std::string why = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                              : "exit code " + std::to_string(WEXITSTATUS(status));
        // A stage that died without a word gets its end recorded by the runner.
        json st = read_stage_status(s.dir, to_string(s.kind));
        if (st.value("status", std::string()) != "failed")
          update_stage_status(s.dir, to_string(s.kind),
                              {{"status", "failed"}, {"ended", now_iso8601()}, {"error", why}});
        std::string error = read_stage_status(s.dir, to_string(s.kind)).value("error", why);
        display.message("FAILED " + label + ": " + error + " (log: " + s.dir + "/log.txt)");
      }
      continue;
    }
    std::vector<ProgressLine> lines;
    for (const auto& r : running)
      lines.push_back({stage_label(plan, r.stage), (fs::path(plan.stages[r.stage].dir) / "progress.json").string()});
    display.update(lines);
    ::usleep(200 * 1000);
  }
  display.finish();
  refresh_states(plan);
  write_plan(plan);
  if (interrupted || stop_level() > 0) return kStageInterrupted;
  return any_failed ? 1 : 0;
}

}  // namespace priorlab
