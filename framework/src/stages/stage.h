// Executing one stage in the current process (the runner starts one process per stage).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "core/json_util.h"
#include "core/plugin_registry.h"
#include "priorlab/agent.h"
#include "priorlab/prior.h"

namespace priorlab {

// Exit codes of a stage process.
inline constexpr int kStageOk = 0;
inline constexpr int kStageFailed = 1;
inline constexpr int kStageInterrupted = 130;
// Another live process is computing the same stage, or has just completed it (a second runner
// whose output folder shares this one's stages): nothing was done; the runner waits for the other
// and reads its result.
inline constexpr int kStageBusy = 75;
// The file descriptor on which a stage started by the local runner writes the one-line reason it
// failed (PRIORLAB_REASON_FD names it), so that the runner can print it even when the disk took
// neither the provenance nor the log.
inline constexpr int kStageReasonFd = 3;

// 0: run on; 1: finish the current episode, checkpoint and stop; 2: stop now.
int stop_level();
// SIGINT/SIGTERM raise the stop level by one each time. `on_own_thread` (a process that computes:
// a stage, demos collect): counted by a thread that waits for them while every other thread
// blocks them, so that no signal interrupts the work. A process that starts stages (the runner)
// keeps a plain handler: a second thread there would make the kernel send each stage its
// parent-death signal once per exiting thread, a "stop at once" where one stop was meant.
void install_stop_handlers(bool on_own_thread = false);

// How the running stage words a fault it could not return from (one thrown where nothing catches
// it: a destructor, a noexcept function, a thread): the train stage adds its step and the
// checkpoint it kept. Empty: the fault's own words.
void set_fault_context(std::function<std::string(const std::string&)> context);

// Writes timestamped lines to stderr (the stage's log.txt) and counts warnings and errors.
class StageLog : public Log {
 public:
  void write(LogLevel level, const std::string& source, const std::string& message) override;
  void info(const std::string& source, const std::string& message) { write(LogLevel::info, source, message); }
  int warnings() const { return warnings_; }
  int errors() const { return errors_; }

 private:
  int warnings_ = 0;
  int errors_ = 0;
};

// The one way a run's agent is assembled (train, eval, `priorlab env render`, `priorlab bench`):
// the agent block of the run config in `stage_spec` ({"run", "inputs"}, as the runner writes
// stage-*.json), the prior fitted for it (inputs.prior, on the seed stream it was fitted with)
// and its demonstrations (inputs.demos), on the agent's seed stream of the run seed. `context`
// brings the rest (threads, device, log, factory).
std::shared_ptr<Agent> assemble_run_agent(PluginRegistry& registry, const json& stage_spec,
                                          const EnvSpec& spec, Context context);
// The run's demonstrations file (inputs.demos/demos.h5), or "" when the run has none.
std::string run_demonstrations_file(const json& stage_spec);
// A prior block of a resolved run config holds one host-level key beside its plugin's own:
// "seed", the seed of the fit, shared by every run seed of a sweep (the manifest schema declares
// it, default 0). The plugin never sees it: it gets Context::seed derived from it.
std::uint64_t prior_block_seed(const json& prior_block);  // that seed as given, 0 when not
std::uint64_t prior_fit_seed(const json& prior_block);    // mix_seed(prior_block_seed, seeds::prior)
json prior_plugin_block(const json& prior_block);         // the block less the host's keys
// The run's prior (inputs.prior), or null when the run has none.
std::shared_ptr<Prior> load_run_prior(PluginRegistry& registry, const json& stage_spec, const EnvSpec* spec,
                                      Context context);

// Everything a stage function gets: the spec written by the runner, the plugins, a log.
struct StageRun {
  json spec;  // {kind, key, dir, run, inputs, threads, plugin_paths, provenance}
  json run;   // the run's resolved config (spec["run"])
  std::string dir;
  int threads = 1;
  PluginRegistry registry;
  StageLog log;

  Context context(std::uint64_t stream) const;  // seed: mix_seed(run seed, stream), a seeds:: stream
  std::string demonstrations_file() const;      // inputs.demos/demos.h5 or demos.file, or ""
  // The run's agent for an environment of this spec, with its prior and demonstrations; the same
  // seed stream for training and evaluation, so both build the same agent.
  std::shared_ptr<Agent> make_agent(const EnvSpec& spec);
  void status(const json& fields);  // update this stage's provenance entry
};

// Runs the stage described by the spec file; returns a kStage* code. Never throws.
int run_stage_file(const std::string& spec_file);

int run_train_stage(StageRun& stage);
int run_eval_stage(StageRun& stage);
int run_demos_stage(StageRun& stage);
int run_prior_stage(StageRun& stage);

// Writes progress.json in the stage folder at most once a second (the runner shows it).
class ProgressFile {
 public:
  ProgressFile(std::string dir, std::string kind, long total);
  void update(long done, const json& extra = json::object(), bool force = false);

 private:
  std::string path_, kind_;
  long total_;
  double started_, last_write_ = -1e9, last_log_ = 0;
  long start_done_ = -1;
};

double monotonic_seconds();

}  // namespace priorlab
