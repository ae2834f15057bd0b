// Training curves drawn by gnuplot (PNG through pngcairo, and SVG): the rolling success rate of
// each run on a common step grid, smoothed by an exponential moving average over 3000 steps
// (docs/reference/paper.md, Evaluation: the paper's Fig. 4), then the mean and a 95% band over
// seeds per method; beside them the training diagnostics of updates.csv drawn the same way (KL to
// the prior, lambda or temperature).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>

#include "execution/process.h"
#include "records/records.h"
#include "reporting/plots.h"
#include "reporting/report.h"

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
// A method's colour: the layout's for it, else the cycle's next.
std::string colour_of(const std::string& method, const std::map<std::string, std::string>& colours,
                      int fallback) {
  const char* cycle[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                         "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  auto it = colours.find(method);
  return it != colours.end() ? it->second : cycle[fallback % 8];
}
}  // namespace

namespace {
// A gnuplot string literal holding exactly `s`, whatever it holds. Single quotes: gnuplot runs
// backquoted text (`...`) inside double-quoted strings and expands @macros outside quotes, but a
// single-quoted string is taken as it is, with '' standing for one quote. A line break would end
// the command and start another, so control characters become spaces.
std::string gp_literal(const std::string& s, bool enhanced_text) {
  std::string out = "'";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      out += ' ';
      continue;
    }
    if (c == '\'') out += '\'';
    // In a title, gnuplot's enhanced text reads _ ^ @ & ~ { } and \ as markup (a subscript after
    // '_'); a backslash before one prints it as it is. '&' as its octal code: the SVG terminal
    // writes an escaped '&' raw, which no SVG reader takes, but the code as "&amp;".
    if (enhanced_text && c == '&') {
      out += "\\046";
      continue;
    }
    if (enhanced_text && std::string_view("_^@~{}\\").find(c) != std::string_view::npos) out += '\\';
    out += c;
  }
  return out + "'";
}
}  // namespace

std::string gp_quote(const std::string& s) { return gp_literal(s, true); }
std::string gp_path(const std::string& s) {
  // A file name must reach gnuplot exactly: one it cannot be given is refused, not changed.
  for (char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      throw UserError(one_line(s) + ": a file name with control characters cannot be given to gnuplot");
  return gp_literal(s, false);
}

void run_gnuplot(const std::string& script, const std::string& base) {
  const std::string gnuplot = find_program("gnuplot");
  if (gnuplot.empty())
    throw UserError("--plots needs gnuplot (Debian package gnuplot-nox): run tools/bootstrap");
  const std::string log = base + ".gnuplot.log";
  std::error_code gone;
  for (const char* ext : {".png", ".svg"}) fs::remove(base + ext, gone);  // an old image proves nothing
  // An absolute script path: a relative one starting with '-' would read as an option.
  ProcessResult r = run_process({gnuplot, fs::absolute(script).string()}, {StderrTo::file, log});
  if (!r.ok())
    throw UserError("gnuplot failed on " + script + " (" + (r.failure.empty() ? "see " + log : r.failure) +
                    ")");
  std::error_code ec;
  if (fs::file_size(log, ec) == 0) fs::remove(log, ec);
  // gnuplot warns and exits 0 when it cannot write its output (a full disk): an image it did not
  // write is a failure here, naming the file.
  for (const char* ext : {".png", ".svg"}) {
    const std::string image = base + ext;
    if (!fs::exists(image, ec) || fs::file_size(image, ec) == 0)
      throw UserError(image + ": gnuplot wrote no image (" +
                      (fs::exists(log, ec) ? "see " + log : "is the disk full?") + ")");
  }
}

namespace {

// One panel's gnuplot commands: its axes and title, then its curves (`plot_cmd`), or, for a
// panel without runs, a note that keeps its place in the row.
std::string panel_script(const CurvePanel& panel, bool in_row, double max_step, const std::string& plot_cmd) {
  std::string head = "set xlabel 'environment steps'\nset ylabel " + gp_quote(panel.ylabel) + "\n" +
                     (panel.unit_range ? "set yrange [0:1]\n" : "set autoscale y\n") + "set grid\nset key " +
                     (in_row ? "below" : "left top") + "\nset title " + gp_quote(panel.title) + "\n";
  if (max_step > 0) head += "set xrange [0:" + format_number(max_step) + "]\n";
  return head + (plot_cmd.empty() ? "set label 1 'no runs yet' at graph 0.4, graph 0.5\nplot "
                                    "[0:1] [0:1] NaN notitle\nunset label 1\n"
                                  : "plot " + plot_cmd + "\n");
}

// The panels side by side as BASE.png and BASE.svg (one gnuplot script, BASE.gp).
std::vector<std::string> draw_panels(const std::string& base, const std::vector<std::string>& plots) {
  const int count = static_cast<int>(plots.size());
  const int width = 900 * count - 200 * (count - 1);
  std::string gp = base + ".gp";
  std::ostringstream out;
  for (const char* terminal : {"png", "svg"}) {
    out << (std::string(terminal) == "png" ? "set terminal pngcairo" : "set terminal svg") << " size "
        << width << ",560 font 'sans,11'\nset output " << gp_path(base + "." + terminal) << "\n";
    if (count > 1) out << "set multiplot layout 1," << count << "\n";
    for (const auto& p : plots) out << p;
    if (count > 1) out << "unset multiplot\n";
  }
  write_text_file(gp, out.str());
  run_gnuplot(gp, base);
  return {base + ".png", base + ".svg"};
}

}  // namespace

std::vector<std::string> write_curve_panels(const std::string& base, const std::vector<CurvePanel>& panels,
                                            double smooth_steps,
                                            const std::map<std::string, std::string>& colours) {
  // Per panel and method, the mean over its runs of each run's curve (points on a common grid,
  // EMA-smoothed) and a 95% percentile-bootstrap band over runs (cut to [0, 1] for rates, at 0
  // for quantities that cannot be negative).
  std::ostringstream data;
  std::vector<std::string> plots;
  int block = 0;
  bool any = false;
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const CurvePanel& panel = panels[p];
    double max_step = panel.max_step;
    if (max_step <= 0)
      for (const auto& [method, runs] : panel.by_method)
        for (const auto& points : runs)
          for (const auto& pt : points) max_step = std::max(max_step, pt.first);
    std::string plot_cmd;
    int index = 0;
    if (max_step > 0) {
      const int n = 201;
      std::vector<double> grid(n);
      for (int i = 0; i < n; ++i) grid[i] = max_step * i / (n - 1);
      for (const auto& [method, runs] : panel.by_method) {
        std::vector<std::vector<double>> curves;
        for (const auto& points : runs)
          if (!points.empty()) curves.push_back(ema_smooth(grid, curve_on_grid(points, grid), smooth_steps));
        if (curves.empty()) continue;
        CurveBand band = bootstrap_band(curves);
        // A comment line of the data file: a line break in the name would start a data line.
        data << "# panel " << p << ", " << one_line(method, 1000) << " (" << curves.size()
             << " runs): step mean low high\n";
        for (int i = 0; i < n; ++i) {
          if (std::isnan(band.mean[i])) continue;  // no run has a point yet
          double lo = band.low[i], hi = band.high[i];
          if (panel.unit_range || panel.nonnegative) lo = std::max(0.0, lo);
          if (panel.unit_range) hi = std::min(1.0, hi);
          data << grid[i] << " " << band.mean[i] << " " << lo << " " << hi << "\n";
        }
        data << "\n\n";
        std::string colour = colour_of(method, colours, index++);
        std::string label =
            method + " (" + std::to_string(curves.size()) + (curves.size() == 1 ? " run)" : " runs)");
        if (!plot_cmd.empty()) plot_cmd += ", \\\n     ";
        plot_cmd += gp_path(base + ".dat") + " index " + std::to_string(block) +
                    " using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '" + colour +
                    "' notitle, " + gp_path(base + ".dat") + " index " + std::to_string(block) +
                    " using 1:2 with lines lw 2 lc rgb '" + colour + "' title " + gp_quote(label);
        ++block;
        any = true;
      }
    }
    plots.push_back(panel_script(panel, panels.size() > 1, max_step, plot_cmd));
  }
  write_text_file(base + ".dat", data.str());
  if (!any) {
    // No runs: no figure, and none left over from a page drawn when there were some.
    std::error_code ec;
    for (const char* ext : {".dat", ".gp", ".png", ".svg"}) fs::remove(base + ext, ec);
    return {};
  }
  return draw_panels(base, plots);
}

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

std::vector<std::pair<double, double>> multiplier_points(const std::string& dir) {
  auto m = updates_column(dir, "lambda");
  return m.empty() ? updates_column(dir, "temperature") : m;
}

std::vector<std::pair<double, double>> metrics_points(const std::string& dir, bool success, int full_window) {
  std::vector<std::pair<double, double>> points;
  fs::path csv = fs::path(dir) / "metrics.csv";
  if (!fs::exists(csv)) return points;
  const auto rows = read_metrics(csv.string());
  // A run that never fills its window (a short test run) keeps every point: there is nothing better to draw.
  const bool fills = !rows.empty() && rows.back().episode >= full_window;
  for (const auto& row : rows) {
    if (success && fills && row.episode < full_window) continue;
    points.push_back(
        {static_cast<double>(row.step), success ? row.rolling_success_rate : row.episode_return});
  }
  return points;
}

int rolling_window_of(const nlohmann::json& config) {
  const auto train =
      config.is_object() ? config.value("train", nlohmann::json::object()) : nlohmann::json::object();
  const auto w = train.value("rolling_window", nlohmann::json());
  return w.is_number_integer() ? std::max(1, w.get<int>()) : 1;
}

std::vector<std::string> write_plots(const std::vector<RunRecord>& runs, const std::string& dir,
                                     double smooth_steps, const std::string& curve,
                                     const std::map<std::string, std::string>& colours) {
  const bool success_curve = curve != "return";
  if (find_program("gnuplot").empty())
    throw UserError("--plots needs gnuplot (Debian package gnuplot-nox): run tools/bootstrap");
  fs::create_directories(dir);
  std::map<std::string, std::map<std::string, std::vector<const RunRecord*>>> by_task;
  for (const auto& r : runs) by_task[r.task][r.method].push_back(&r);
  std::vector<std::string> written;
  auto add = [&](const std::vector<std::string>& files) {
    written.insert(written.end(), files.begin(), files.end());
  };
  for (const auto& [task, methods] : by_task) {
    RunPoints curves, kl, multiplier;
    for (const auto& [method, group] : methods)
      for (const RunRecord* r : group) {
        auto points = metrics_points(r->dir, success_curve, rolling_window_of(r->config));
        if (!points.empty()) curves[method].push_back(points);
        // The training diagnostics (updates.csv): the KL to the prior, and the policy
        // constraint's multiplier or SAC's temperature, each where the agent reports it.
        auto k = updates_column(r->dir, "kl");
        if (!k.empty()) kl[method].push_back(k);
        auto m = multiplier_points(r->dir);
        if (!m.empty()) multiplier[method].push_back(m);
      }
    const std::string name = sanitise(task);
    add(write_curve_panels((fs::path(dir) / ("curves_" + name)).string(),
                           {{task, success_curve ? "success rate (last 20 episodes)" : "episode return",
                             success_curve, false, curves}},
                           smooth_steps, colours));
    add(write_curve_panels(
        (fs::path(dir) / ("kl_" + name)).string(),
        {{task + ": KL(agent || prior)", "KL to the expert prior (batch mean)", false, true, kl}},
        smooth_steps, colours));
    add(write_curve_panels((fs::path(dir) / ("multiplier_" + name)).string(),
                           {{task + ": policy constraint's lambda, SAC's temperature", "lambda / temperature",
                             false, true, multiplier}},
                           smooth_steps, colours));
  }
  return written;
}

}  // namespace priorlab
