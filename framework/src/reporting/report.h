// Results tables from run folders: per task and method, the success rate over seeds with a 95%
// stratified-bootstrap confidence interval and the interquartile mean (rliable's recommended
// aggregates), the duration of successful episodes, and the paper's number beside ours.
#pragma once

#include <functional>
#include <map>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "core/json_util.h"

namespace priorlab {

struct RunRecord {
  std::string dir, method, task;
  int seed = 0;
  json config, eval;  // eval: {} when the run has none yet
  std::string status;
  // The cell of a results-site layout the run fills (config "report"): its table ("" for the
  // layout's main table), row (default: the method) and task (default: the task).
  std::string paper_table, paper_row, paper_task;
};

// Finds run folders (config.json + provenance.json with a train stage) under each path; for an
// output folder of `priorlab run` (it has plan.json), the runs of its latest plan.
std::vector<RunRecord> find_runs(const std::vector<std::string>& paths);

// Interquartile mean: the mean of the middle half (scipy.stats.trim_mean(x, 0.25)).
double interquartile_mean(std::vector<double> values);
// Percentile interval of the mean of the strata means, resampling runs within each stratum
// (task) with replacement. `strata` holds one vector of per-run scores per task.
std::pair<double, double> stratified_bootstrap_ci(const std::vector<std::vector<double>>& strata,
                                                  int resamples = 2000, double level = 0.95,
                                                  std::uint64_t seed = 0);
// A 95% percentile interval of f(mean of a resample of `a`, mean of a resample of `b`), the two
// samples resampled independently (`resamples` times, seeded): the difference or the ratio of two
// methods' mean durations. NaNs when either sample is empty.
std::pair<double, double> two_sample_ci(const std::vector<double>& a, const std::vector<double>& b,
                                        const std::function<double(double, double)>& f, int resamples = 2000,
                                        std::uint64_t seed = 0);
// The same over any number of samples: f of their resampled means (the difference of two
// differences, Tables 4-5's "grows with difficulty").
std::pair<double, double> resampled_means_ci(const std::vector<std::vector<double>>& samples,
                                             const std::function<double(const std::vector<double>&)>& f,
                                             int resamples = 2000, std::uint64_t seed = 0);
double sample_sd(const std::vector<double>& values);
// NaN for no values.
double mean_of(const std::vector<double>& values);
// paper_results.json's cell table/row/task; null when it has none.
json paper_cell(const json& paper, const std::string& table, const std::string& row, const std::string& task);
// A statistic as JSON: NaN (no data) and infinities as null.
json number_or_null(double v);

struct SiteLayout;
// A run's table in `layout`: its paper_table, else the layout's main table.
std::string table_of(const RunRecord& run, const SiteLayout& layout);

// The report as JSON: {"cells": [...per task and method...], "overall": [...per method...]}; the
// paper's numbers beside each cell from the run's table of `layout` (and its duration table).
json build_report(const std::vector<RunRecord>& runs, const json& paper, const SiteLayout& layout);

std::string render_report(const json& report, const std::string& format);

// rliable's input: per method, a runs x tasks matrix of one score per run (`score`: an eval.json
// aggregate field, "success_rate" in 0..1 or "return_mean"). Row r of every task is the method's
// r-th seed in ascending order (rliable's runs), columns the tasks in name order; null where a
// method has no evaluated run for that seed and task. {"score", "tasks", "methods": {M: {"seeds",
// "matrix"}}}. score_matrices_csv: the same as rows method,seed,TASK...
json score_matrices(const std::vector<RunRecord>& runs, const std::string& score);
std::string score_matrices_csv(const json& scores);

// A data file the build and an install carry: `env_var`'s file, else share/priorlab/NAME beside the
// executable, else the build tree's; "" when none exists.
std::string find_share_file(const std::string& name, const char* env_var);
// The paper's numbers: --paper FILE, PRIORLAB_PAPER_RESULTS, or the shared reference copy.
json load_paper_results(const std::string& explicit_file);

// Training curves (rolling success vs steps, mean and 95% band over seeds), one figure per task,
// written as PNG and SVG by gnuplot. Returns the files written.
// `curve` is "success" (the rolling success rate, the paper's Fig. 4) or "return" (episode
// return, for tasks without a goal such as pendulum). `colours`: a method's colour (a results-site
// layout's), others from a fixed cycle.
std::vector<std::string> write_plots(const std::vector<RunRecord>& runs, const std::string& dir,
                                     double smooth_steps = 3000.0, const std::string& curve = "success",
                                     const std::map<std::string, std::string>& colours = {});

// Wilson score interval of a binomial proportion k/n, in [0, 1] (the paper protocol's interval:
// one policy's 50 test episodes).
std::pair<double, double> wilson_interval(int successes, int trials, double z = 1.959963984540054);

// rliable's probability of improvement P(X > Y): per task, the share of run pairs (x_i, y_j) with
// x_i > y_j, counting ties half; averaged over the tasks both have runs on. Strata: per task.
double probability_of_improvement(const std::vector<std::vector<double>>& x,
                                  const std::vector<std::vector<double>>& y);
// Percentile interval of a statistic of (x strata, y strata) over stratified resamples: each
// task's runs of x and of y resampled with replacement, independently.
std::pair<double, double> probability_of_improvement_ci(const std::vector<std::vector<double>>& x,
                                                        const std::vector<std::vector<double>>& y,
                                                        int resamples = 2000, std::uint64_t seed = 0);
// The IQM of all runs of all tasks pooled, and its stratified-bootstrap percentile interval.
std::pair<double, double> interquartile_mean_ci(const std::vector<std::vector<double>>& strata,
                                                int resamples = 2000, std::uint64_t seed = 0);

// Mean over runs of curves on one grid (NaN where no run has a value yet) and its 95% percentile
// bootstrap band: runs resampled with replacement, the same resample for every grid point.
struct CurveBand {
  std::vector<double> mean, low, high;
};
CurveBand bootstrap_band(const std::vector<std::vector<double>>& curves, int resamples = 1000,
                         std::uint64_t seed = 0, double level = 0.95);

// The headline claim's number. SAC's final training success is its mean curve's value at the
// last grid point; `step` is the first grid step at which ours' mean curve reaches it (NaN when
// it never does) and `fraction` that step over SAC's steps (the grid's last). The interval
// resamples both methods' runs; a resample in which ours never reaches SAC's final value counts
// as +infinity, so `high` is null (reported "not reached") when more than 2.5% of them do;
// `reached_share` is the share of resamples in which ours reaches it.
// The paper's "about 30% of SAC's steps", read two ways from the same mean curves (Fig. 4):
// target = SAC's final success (its mean curve at the last step); step = the first step ours'
// mean curve reaches it. Reading 1: fraction = step / SAC's budget. Reading 2: of_sac_step =
// step / sac_step, the first step at which SAC's own mean curve reaches its final value. Both
// come with 95% bootstrap intervals (the runs of both methods resampled; a resample where ours
// never gets there counts as +infinity).
struct SampleEfficiency {
  double target = 0, step = 0, fraction = 0, low = 0, high = 0, reached_share = 0;
  double sac_step = 0, of_sac_step = 0, of_sac_low = 0, of_sac_high = 0;
  bool reached = false;
};
SampleEfficiency sample_efficiency(const std::vector<double>& grid,
                                   const std::vector<std::vector<double>>& sac_curves,
                                   const std::vector<std::vector<double>>& ours_curves, int resamples = 2000,
                                   std::uint64_t seed = 0);

// Curve helpers, exposed for tests.
std::vector<double> curve_on_grid(const std::vector<std::pair<double, double>>& points,
                                  const std::vector<double>& grid);
std::vector<double> ema_smooth(const std::vector<double>& grid, const std::vector<double>& values,
                               double span_steps);

}  // namespace priorlab
