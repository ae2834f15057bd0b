// Results tables from run folders: per task and method, the success rate over seeds with a 95%
// stratified-bootstrap confidence interval and the interquartile mean (rliable's recommended
// aggregates), the duration of successful episodes, and the paper's number beside ours.
#pragma once

#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "json_util.h"

namespace priorlab {

struct RunRecord {
  std::string dir, method, task;
  int seed = 0;
  json config, eval;        // eval: {} when the run has none yet
  std::string status;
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
double sample_sd(const std::vector<double>& values);

// The report as JSON: {"cells": [...per task and method...], "overall": [...per method...]}.
json build_report(const std::vector<RunRecord>& runs, const json& paper);

std::string render_report(const json& report, const std::string& format);

// The paper's numbers: --paper FILE, PRIORLAB_PAPER_RESULTS, or the shared reference copy.
json load_paper_results(const std::string& explicit_file);

// Training curves (rolling success vs steps, mean and 95% band over seeds), one figure per task,
// written as PNG and SVG by gnuplot. Returns the files written.
// `curve` is "success" (the rolling success rate, the paper's Fig. 4) or "return" (episode
// return, for tasks without a goal such as pendulum).
std::vector<std::string> write_plots(const std::vector<RunRecord>& runs, const std::string& dir,
                                     double smooth_steps = 3000.0, const std::string& curve = "success");

// Curve helpers, exposed for tests.
std::vector<double> curve_on_grid(const std::vector<std::pair<double, double>>& points,
                                  const std::vector<double>& grid);
std::vector<double> ema_smooth(const std::vector<double>& grid, const std::vector<double>& values,
                               double span_steps);

}  // namespace priorlab
