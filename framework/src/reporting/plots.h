// Figure helpers shared by `report --plots` and the results site (gnuplot, PNG and SVG).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace priorlab {

// Per method, one (step, value) series per run.
using RunPoints = std::map<std::string, std::vector<std::vector<std::pair<double, double>>>>;

struct CurvePanel {
  std::string title, ylabel;
  bool unit_range = false;   // a rate: y in [0, 1]
  bool nonnegative = false;  // the band is cut at 0
  RunPoints by_method;
  double max_step = 0;  // x range; 0: the last point of any run
};

// One figure of panels side by side (base.png, base.svg, with base.dat and base.gp beside them):
// per method, the mean of its runs' EMA-smoothed curves and a 95% bootstrap band over runs.
// Empty when no panel has a point. A method takes its colour from `colours` (a results-site
// layout's), else from a fixed cycle in the order of the panel's methods.
std::vector<std::string> write_curve_panels(const std::string& base, const std::vector<CurvePanel>& panels,
                                            double smooth_steps,
                                            const std::map<std::string, std::string>& colours = {});

// (step, value) of one column of a run's updates.csv; empty when the file or column is missing.
std::vector<std::pair<double, double>> updates_column(const std::string& dir, const std::string& column);
// (step, value) of the multiplier an agent reports: the policy constraint's lambda, else SAC's
// temperature; empty when it reports neither.
std::vector<std::pair<double, double>> multiplier_points(const std::string& dir);
// (step, rolling success rate or episode return) from a run's metrics.csv; empty without one.
// The success rate starts at episode `full_window`, the first whose rolling window is full:
// before it the rate is over fewer episodes (a lucky first episode reads as 100%). A run that
// never fills its window keeps all its points.
std::vector<std::pair<double, double>> metrics_points(const std::string& dir, bool success,
                                                      int full_window = 1);
// A run config's train.rolling_window, 1 where it has none.
int rolling_window_of(const nlohmann::json& config);

// gnuplot string literals that hold exactly a string and run nothing, whatever it holds (a method
// or task name from someone's ledger): single-quoted, control characters as spaces. gp_quote is
// for titles and labels (enhanced-text markup characters printed as they are: value_penalty, not
// value with a subscript); gp_path for file names.
std::string gp_quote(const std::string& s);
std::string gp_path(const std::string& s);
// Runs gnuplot on a script (no shell); throws UserError pointing at base.gnuplot.log when it fails.
void run_gnuplot(const std::string& script, const std::string& base);

}  // namespace priorlab
