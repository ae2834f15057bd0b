// Executes a plan: each stage in its own process (libsumo allows one simulation per process,
// and a crash must not take the sweep down), up to --jobs at once, or as Slurm job arrays.
#pragma once

#include <string>
#include <vector>

#include "plan.h"

namespace priorlab {

struct RunOptions {
  int jobs = 1;
  std::string backend = "local";  // local | slurm
  std::string executable;         // this priorlab binary (re-executed for each stage)
  int cores = 0;                  // 0: the machine's
  bool quiet = false;
};

// Exit code: 0 when every stage finished, 1 when any failed, 130 when interrupted.
int run_plan(Plan& plan, const Manifest& manifest, const RunOptions& options);

// Threads per job so that `jobs` processes do not oversubscribe `cores`.
int threads_per_job(int requested, int jobs, int cores);

// The spec file a stage process reads (also used by the Slurm backend).
json stage_spec(const Plan& plan, const Manifest& manifest, int stage_index, int threads);

int submit_slurm(Plan& plan, const Manifest& manifest, const RunOptions& options);

}  // namespace priorlab
