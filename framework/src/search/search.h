// Adaptive search (a manifest's sweep.search, docs/manifests.md "Adaptive search"): Optuna
// proposes each trial's settings, each trial is one ordinary run per point of the sweep's grid
// and list (its own folders, stages, cache and ledger records), and its objective is told back.
// The study lives in Optuna's storage (a journal file by default), which any number of
// `priorlab run` workers share; the host talks to Optuna through a small Python bridge
// (optuna_bridge.py, compiled in) started once per step.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/json_util.h"
#include "execution/runner.h"
#include "experiment/manifest.h"

namespace priorlab {

struct SearchSpec {
  json block;               // sweep.search, defaults filled, storage resolved
  std::string study;        // the study's name (default: the manifest's name)
  std::string storage;      // a journal file (absolute) or a storage URL
  std::string lock;         // the file the bridge locks while it counts and asks
  std::string metric;       // test_success | test_return | best_training_return | last_training_return
  int window = 20;          // episodes of the training-return metrics
  int trials = 0;           // the study's size, every trial counted whatever its end
  std::string snapshot;     // OUT/search/<study>.json: the study as the last step left it
  long prune_interval = 0;  // sweep.search.pruner.interval_steps; 0: no pruner
};

// sweep.search of a loaded manifest, resolved against the run's output folder; false when the
// manifest has none.
bool search_spec(const Manifest& manifest, const std::string& out_dir, SearchSpec* spec);

// One run's objective from its folder (eval.json, metrics.csv); `why` says what is missing.
struct Objective {
  bool ok = false;
  double value = 0;
  std::string why;
};
Objective run_objective(const std::string& run_dir, const SearchSpec& spec);

// The best mean over `window` consecutive entries (all of them when there are fewer), and the
// mean of the last `window`: the training-return objectives, on metrics.csv's returns.
double best_window_mean(const std::vector<double>& values, int window);
double last_window_mean(const std::vector<double>& values, int window);

// A trial's training curve for the pruner: at each multiple s of `interval` up to the least of
// `reachable` (per run: the steps whose episodes are all in its metrics.csv), the mean over the
// runs of the mean return of each run's last `window` episodes that ended by step s. `runs` are
// the runs' (episode end step, return); a step where a run has no episode yet is left out.
std::vector<std::pair<long, double>> training_curve(
    const std::vector<std::vector<std::pair<double, double>>>& runs, const std::vector<long>& reachable,
    long interval, int window);

// The Python interpreter with Optuna: PRIORLAB_PYTHON, else Debian's /usr/bin/python3 (a pyenv
// shim earlier on PATH has none of Debian's packages), else python3 on PATH.
std::string search_python();

// Runs a bridge command ("step", "summary") with a JSON request; its answer, or a UserError with
// the bridge's one line.
json optuna_bridge(const std::string& command, const json& request);

// Loads the manifest with extra --set overrides (the trials' sweep.list); false when invalid,
// its problems printed.
using ManifestLoader = std::function<bool(const std::vector<std::string>& extra_sets, Manifest*)>;

// The search: asks for trials, runs them `options.jobs` runs at a time, tells each result (a
// failed run fails its trial, never a zero), and reclaims this machine's trials whose worker was
// killed (they resume from their checkpoints). Exit code as run_plan's: 0, 1 when a trial
// failed, 130 when interrupted (rerun to resume), 2 when the search itself cannot go on.
int run_search(const Manifest& base, const ManifestLoader& load, const std::string& out_dir,
               const std::string& ledger_dir, RunOptions options);

// The study's trials, best trial and parameter importances (Optuna's fANOVA), as the bridge's
// summary gives them; written to spec.snapshot too.
json search_summary(const SearchSpec& spec);

// The snapshots under an output folder (OUT/search/*.json), for `priorlab report`.
std::vector<json> search_snapshots(const std::string& out_dir);

// The study as Markdown: trials, best, importances; and the objective over trials as a gnuplot
// PNG in `plots_dir` (skipped when empty), whose path is added to `written`.
std::string render_search(const json& snapshot, const std::string& plots_dir,
                          std::vector<std::string>* written);

}  // namespace priorlab
