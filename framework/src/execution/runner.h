// Executes a plan: each stage in its own process (libsumo allows one simulation per process,
// and a crash must not take the sweep down), up to --jobs at once, or as Slurm job arrays.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "experiment/plan.h"

namespace priorlab {

struct RunOptions {
  int jobs = 0;                   // 0 (--jobs not given): default_jobs
  std::string backend = "local";  // local | slurm
  std::string executable;         // this priorlab binary (re-executed for each stage)
  int cores = 0;                  // 0: the machine's
  bool quiet = false;
  std::vector<std::string> sbatch_args;  // Slurm: extra #SBATCH lines (--sbatch), after the manifest's
  bool holds_folder_lock = false;  // the caller holds the output folder's lock (a search, for all its steps)
  // Asked about once a second with the running stages (plan indices): the stages it returns are
  // stopped for good (a search's pruner). A running one is asked to stop once (it finishes its
  // episode and checkpoints, as on one Ctrl-C) and is not restarted; a pending one is not started;
  // neither counts as failed or interrupted, and the stages that read them are skipped.
  std::function<std::vector<int>(const std::vector<int>& running)> watch;
};

// Exit code: 0 when every stage finished, 1 when any failed, 130 when interrupted.
int run_plan(Plan& plan, const Manifest& manifest, const RunOptions& options);

// Threads per job so that `jobs` processes do not oversubscribe `cores`.
int threads_per_job(int requested, int jobs, int cores);

// Jobs when --jobs is not given: a sweep (more than one run) runs one one-thread job per core,
// which goes through it faster than one job with every core (docs/agents.md, "A sweep on
// 2 cores": two one-thread training jobs side by side against one two-thread job); a single run
// gets one job and the cores as its threads.
int default_jobs(std::size_t runs, int cores);

// The spec file a stage process reads (also used by the Slurm backend).
json stage_spec(const Plan& plan, const Manifest& manifest, int stage_index, int threads);

// One job per stage, after the jobs of the stages it reads (slurm.cpp).
int submit_slurm(Plan& plan, const Manifest& manifest, const RunOptions& options);

// `priorlab status OUT`: every run of OUT's plans with each stage's state (done, running with
// its progress, queued with Slurm's reason, interrupted, failed with the reason, todo), from the
// run folders and, for submitted jobs (OUT/slurm/jobs.json), the queue.
json run_status(const std::string& out_dir);
std::string format_status(const json& status);

}  // namespace priorlab
