// Training curves drawn by gnuplot (PNG through pngcairo, and SVG): the rolling success rate of
// each run on a common step grid, smoothed by an exponential moving average over 3000 steps
// (FACTS.md: the paper's Fig. 4), then the mean and a 95% band over seeds per method; beside
// them the training diagnostics of updates.csv drawn the same way (KL to the prior, lambda or
// temperature).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "records.h"
#include "report.h"

namespace priorlab {
namespace fs = std::filesystem;

std::vector<double> curve_on_grid(const std::vector<std::pair<double, double>>& points,
                                  const std::vector<double>& grid) {
  // The rolling rate is a step function: its value at x is that of the last episode ended by x;
  // before the first episode ends there is no value (NaN), rather than a made-up zero.
  std::vector<double> out;
  out.reserve(grid.size());
  std::size_t j = 0;
  double current = std::nan("");
  for (double x : grid) {
    while (j < points.size() && points[j].first <= x) current = points[j++].second;
    out.push_back(current);
  }
  return out;
}

std::vector<double> ema_smooth(const std::vector<double>& grid, const std::vector<double>& values,
                               double span_steps) {
  // Starts at the first value there is, so that the curve is not dragged from an invented 0.
  std::vector<double> out(values.size(), std::nan(""));
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(values[i])) continue;
    if (i == 0 || std::isnan(out[i - 1])) {
      out[i] = values[i];
      continue;
    }
    double w = span_steps > 0 ? 1.0 - std::exp(-(grid[i] - grid[i - 1]) / span_steps) : 1.0;
    out[i] = out[i - 1] + w * (values[i] - out[i - 1]);
  }
  return out;
}

namespace {
std::string sanitise(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return out.empty() ? "task" : out;
}
std::string gp_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '_') out += "\\\\";  // gnuplot's enhanced text would subscript after '_'
    out += c;
  }
  return out + "\"";
}
// One figure: per method, the mean over its runs of each run's curve (points on a common
// 200-step grid, EMA-smoothed) with a 95% band (cut to [0, 1] for rates, at 0 for quantities
// that cannot be negative); PNG and SVG as base.png/.svg. Empty: nothing to draw (no run has a
// point).
using RunPoints = std::map<std::string, std::vector<std::vector<std::pair<double, double>>>>;
std::vector<std::string> write_curve_figure(const std::string& base, const std::string& title,
                                            const std::string& ylabel, bool unit_range, bool nonnegative,
                                            const RunPoints& by_method, double smooth_steps) {
  double max_step = 0;
  for (const auto& [method, runs] : by_method)
    for (const auto& points : runs)
      for (const auto& p : points) max_step = std::max(max_step, p.first);
  if (max_step <= 0) return {};
  const int n = 200;
  std::vector<double> grid(n);
  for (int i = 0; i < n; ++i) grid[i] = max_step * i / (n - 1);
  std::ofstream data(base + ".dat");
  std::string plot_cmd;
  int block = 0;
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  for (const auto& [method, runs] : by_method) {
    std::vector<std::vector<double>> curves;
    for (const auto& points : runs)
      if (!points.empty()) curves.push_back(ema_smooth(grid, curve_on_grid(points, grid), smooth_steps));
    if (curves.empty()) continue;
    data << "# " << method << " (" << curves.size() << " runs): step mean low high\n";
    for (int i = 0; i < n; ++i) {
      std::vector<double> v;
      for (const auto& c : curves)
        if (!std::isnan(c[i])) v.push_back(c[i]);
      if (v.empty()) continue;  // no run has a point yet
      double m = 0;
      for (double x : v) m += x;
      m /= static_cast<double>(v.size());
      double half = v.size() > 1 ? 1.96 * sample_sd(v) / std::sqrt(static_cast<double>(v.size())) : 0.0;
      double lo = m - half, hi = m + half;
      if (unit_range || nonnegative) lo = std::max(0.0, lo);
      if (unit_range) hi = std::min(1.0, hi);
      data << grid[i] << " " << m << " " << lo << " " << hi << "\n";
    }
    data << "\n\n";
    std::string colour = colours[block % 8];
    std::string label = method + " (" + std::to_string(curves.size()) + " runs)";
    if (!plot_cmd.empty()) plot_cmd += ", \\\n     ";
    plot_cmd += "'" + base + ".dat' index " + std::to_string(block) +
                " using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '" + colour +
                "' notitle, '" + base + ".dat' index " + std::to_string(block) +
                " using 1:2 with lines lw 2 lc rgb '" + colour + "' title " + gp_quote(label);
    ++block;
  }
  data.close();
  if (plot_cmd.empty()) return {};
  std::string script = "set xlabel 'environment steps'\nset ylabel " + gp_quote(ylabel) + "\n" +
                       (unit_range ? "set yrange [0:1]\n" : "") + "set grid\nset key left top\nset title " +
                       gp_quote(title) + "\n";
  std::string gp = base + ".gp";
  std::ofstream out(gp);
  out << "set terminal pngcairo size 900,560 font 'sans,11'\nset output '" << base << ".png'\n"
      << script << "plot " << plot_cmd << "\n"
      << "set terminal svg size 900,560 font 'sans,11'\nset output '" << base << ".svg'\nreplot\n";
  out.close();
  std::string command = "gnuplot '" + gp + "' 2>'" + base + ".gnuplot.log'";
  if (std::system(command.c_str()) != 0)
    throw UserError("gnuplot failed on " + gp + " (see " + base + ".gnuplot.log)");
  return {base + ".png", base + ".svg"};
}

// (step, value) of one column of a run's updates.csv; empty when the file or column is missing.
std::vector<std::pair<double, double>> updates_column(const std::string& dir, const std::string& column) {
  std::vector<std::pair<double, double>> out;
  std::ifstream in(fs::path(dir) / "updates.csv");
  std::string line;
  if (!std::getline(in, line)) return out;
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    for (std::string name; std::getline(ss, name, ',');) names.push_back(name);
  }
  auto at = std::find(names.begin(), names.end(), column);
  if (at == names.end()) return out;
  const std::size_t index = static_cast<std::size_t>(at - names.begin());
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string part; std::getline(ss, part, ',');) f.push_back(part);
    if (f.size() <= index || f[index].empty()) continue;
    out.push_back({std::stod(f[0]), std::stod(f[index])});
  }
  return out;
}

}  // namespace

std::vector<std::string> write_plots(const std::vector<RunRecord>& runs, const std::string& dir,
                                     double smooth_steps, const std::string& curve) {
  const bool success_curve = curve != "return";
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
    throw UserError("--plots needs gnuplot (Debian package gnuplot-nox): run tools/bootstrap");
  fs::create_directories(dir);
  std::map<std::string, std::map<std::string, std::vector<const RunRecord*>>> by_task;
  for (const auto& r : runs) by_task[r.task][r.method].push_back(&r);
  std::vector<std::string> written;
  auto add = [&](const std::vector<std::string>& files) { written.insert(written.end(), files.begin(), files.end()); };
  for (const auto& [task, methods] : by_task) {
    RunPoints curves, kl, multiplier;
    for (const auto& [method, group] : methods)
      for (const RunRecord* r : group) {
        fs::path csv = fs::path(r->dir) / "metrics.csv";
        if (fs::exists(csv)) {
          std::vector<std::pair<double, double>> points;
          for (const auto& row : read_metrics(csv.string()))
            points.push_back({static_cast<double>(row.step), success_curve ? row.rolling_success_rate : row.episode_return});
          curves[method].push_back(points);
        }
        // The training diagnostics (updates.csv): the KL to the prior, and the policy
        // constraint's multiplier or SAC's temperature, each where the agent reports it.
        auto k = updates_column(r->dir, "kl");
        if (!k.empty()) kl[method].push_back(k);
        auto m = updates_column(r->dir, "lambda");
        if (m.empty()) m = updates_column(r->dir, "temperature");
        if (!m.empty()) multiplier[method].push_back(m);
      }
    const std::string name = sanitise(task);
    add(write_curve_figure((fs::path(dir) / ("curves_" + name)).string(), task,
                           success_curve ? "success rate (last 20 episodes)" : "episode return", success_curve,
                           false, curves, smooth_steps));
    add(write_curve_figure((fs::path(dir) / ("kl_" + name)).string(), task + ": KL(agent || prior)",
                           "KL to the expert prior (batch mean)", false, true, kl, smooth_steps));
    add(write_curve_figure((fs::path(dir) / ("multiplier_" + name)).string(),
                           task + ": policy constraint's lambda, SAC's temperature", "lambda / temperature", false,
                           true, multiplier, smooth_steps));
  }
  return written;
}

}  // namespace priorlab
