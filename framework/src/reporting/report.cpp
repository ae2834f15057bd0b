#include "reporting/report.h"
#include "reporting/site_layout.h"

#include "core/plugin_registry.h"
#include "execution/process.h"
#include "experiment/plan.h"
#include "records/checksums.h"
#include "records/ledger.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <tuple>

namespace priorlab {
namespace fs = std::filesystem;

std::vector<RunRecord> find_runs(const std::vector<std::string>& paths) {
  std::vector<RunRecord> runs;
  std::set<std::tuple<std::string, std::string, std::string>> seen;
  // `labels`: the plan's entry for the run (method, task, report) when it came from a plan: a run
  // folder two manifests share (SAC in both left turns) is reported under each one's labels.
  auto consider = [&](const fs::path& dir, const json& labels) {
    fs::path config = dir / "config.json", prov = dir / "provenance.json";
    std::error_code ec;
    if (!fs::exists(config, ec) || !fs::exists(prov, ec)) return;
    verify_checksums(dir.string(), "run record");  // a ledger's records carry checksums
    verify_run_seals(dir.string());                // a run folder's stages seal what they wrote
    json p = read_json_file(prov.string());
    if (!p.contains("stages") || !p["stages"].contains("train")) return;
    RunRecord r;
    r.dir = dir.string();
    r.config = read_json_file(config.string());
    for (const char* key : {"method", "task", "report"})
      if (labels.contains(key)) r.config[key] = labels[key];
    r.method = r.config.value("method", "");
    r.task = r.config.value("task", "");
    // An unseeded run (BC) stands for every seed of its sweep once.
    if (!seen.insert({fs::weakly_canonical(dir, ec).string(), r.task, r.method}).second) return;
    r.seed = r.config.value("seed", 0);
    r.status = p.value("status", "");
    json rep = r.config.value("report", json::object());
    r.paper_table = rep.value("paper_table", std::string());
    r.paper_row = rep.value("paper_row", r.method);
    r.paper_task = rep.value("paper_task", r.task);
    if (fs::exists(dir / "eval.json", ec)) r.eval = read_json_file((dir / "eval.json").string());
    runs.push_back(r);
  };
  for (const auto& path : paths) {
    std::error_code ec;
    if (!fs::is_directory(path, ec)) throw UserError(path + ": not a folder");
    // An output folder of `priorlab run`: the runs of each manifest's latest plan (plans/), not
    // folders left behind by earlier versions of the manifests.
    std::vector<std::string> plans = plan_files(path);
    if (!plans.empty()) {
      // A ledger's plans name their run folders relative to the ledger.
      for (const auto& plan : plans)
        for (const auto& run : read_json_file(plan).value("runs", json::array())) {
          fs::path dir = run.value("dir", std::string());
          consider(dir.is_relative() ? fs::path(path) / dir : dir, run);
        }
      continue;
    }
    consider(path, json::object());
    for (auto it = fs::recursive_directory_iterator(path, ec); it != fs::recursive_directory_iterator();
         ++it) {
      if (!it->is_directory()) continue;
      std::string name = it->path().filename().string();
      if (name == "checkpoint" || name == "checkpoint.old" || name == "checkpoint.tmp" ||
          is_partial_record(it->path())) {
        it.disable_recursion_pending();
        continue;
      }
      consider(it->path(), json::object());
    }
  }
  std::sort(runs.begin(), runs.end(), [](const RunRecord& a, const RunRecord& b) {
    return std::tie(a.task, a.method, a.seed, a.dir) < std::tie(b.task, b.method, b.seed, b.dir);
  });
  return runs;
}

double interquartile_mean(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  std::size_t cut = static_cast<std::size_t>(0.25 * static_cast<double>(v.size()));
  double sum = 0;
  for (std::size_t i = cut; i < v.size() - cut; ++i) sum += v[i];
  return sum / static_cast<double>(v.size() - 2 * cut);
}

double sample_sd(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

namespace {
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::nan("");
  double pos = q * static_cast<double>(sorted.size() - 1);
  std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  // Exact positions and equal neighbours first: the interpolation below is NaN at infinities.
  if (pos == static_cast<double>(lo) || sorted[hi] == sorted[lo]) return sorted[lo];
  if (std::isinf(sorted[hi])) return sorted[hi];
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}
}  // namespace

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

std::pair<double, double> stratified_bootstrap_ci(const std::vector<std::vector<double>>& strata,
                                                  int resamples, double level, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> stats;
  stats.reserve(resamples);
  for (int b = 0; b < resamples; ++b) {
    double total = 0;
    int used = 0;
    for (const auto& s : strata) {
      if (s.empty()) continue;
      double sum = 0;
      for (std::size_t i = 0; i < s.size(); ++i) sum += s[rng() % s.size()];
      total += sum / static_cast<double>(s.size());
      ++used;
    }
    stats.push_back(used ? total / used : std::nan(""));
  }
  std::sort(stats.begin(), stats.end());
  double alpha = (1.0 - level) / 2.0;
  return {quantile(stats, alpha), quantile(stats, 1.0 - alpha)};
}

std::pair<double, double> resampled_means_ci(const std::vector<std::vector<double>>& samples,
                                             const std::function<double(const std::vector<double>&)>& f,
                                             int resamples, std::uint64_t seed) {
  for (const auto& s : samples)
    if (s.empty()) return {std::nan(""), std::nan("")};
  std::mt19937_64 rng(seed);
  std::vector<double> stats, means(samples.size());
  stats.reserve(resamples);
  for (int i = 0; i < resamples; ++i) {
    for (std::size_t k = 0; k < samples.size(); ++k) {  // in order: the order of the draws is the seed's
      const auto& v = samples[k];
      double sum = 0;
      for (std::size_t j = 0; j < v.size(); ++j) sum += v[rng() % v.size()];
      means[k] = sum / static_cast<double>(v.size());
    }
    stats.push_back(f(means));
  }
  std::sort(stats.begin(), stats.end());
  return {quantile(stats, 0.025), quantile(stats, 0.975)};
}

std::pair<double, double> two_sample_ci(const std::vector<double>& a, const std::vector<double>& b,
                                        const std::function<double(double, double)>& f, int resamples,
                                        std::uint64_t seed) {
  return resampled_means_ci(
      {a, b}, [&](const std::vector<double>& m) { return f(m[0], m[1]); }, resamples, seed);
}

std::pair<double, double> wilson_interval(int k, int n, double z) {
  if (n <= 0) return {std::nan(""), std::nan("")};
  const double p = static_cast<double>(k) / n, z2 = z * z, nn = static_cast<double>(n);
  const double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
  const double half = z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / (1 + z2 / nn);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

namespace {
double improvement_share(const std::vector<double>& x, const std::vector<double>& y) {
  double s = 0;
  for (double a : x)
    for (double b : y) s += a > b ? 1.0 : (a == b ? 0.5 : 0.0);
  return s / static_cast<double>(x.size() * y.size());
}
std::vector<double> resample(const std::vector<double>& v, std::mt19937_64& rng) {
  std::vector<double> out(v.size());
  for (auto& x : out) x = v[rng() % v.size()];
  return out;
}
}  // namespace

double probability_of_improvement(const std::vector<std::vector<double>>& x,
                                  const std::vector<std::vector<double>>& y) {
  double total = 0;
  int tasks = 0;
  for (std::size_t t = 0; t < std::min(x.size(), y.size()); ++t) {
    if (x[t].empty() || y[t].empty()) continue;
    total += improvement_share(x[t], y[t]);
    ++tasks;
  }
  return tasks ? total / tasks : std::nan("");
}

std::pair<double, double> probability_of_improvement_ci(const std::vector<std::vector<double>>& x,
                                                        const std::vector<std::vector<double>>& y,
                                                        int resamples, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> stats;
  for (int b = 0; b < resamples; ++b) {
    std::vector<std::vector<double>> rx, ry;
    for (std::size_t t = 0; t < std::min(x.size(), y.size()); ++t) {
      if (x[t].empty() || y[t].empty()) continue;
      rx.push_back(resample(x[t], rng));
      ry.push_back(resample(y[t], rng));
    }
    if (rx.empty()) return {std::nan(""), std::nan("")};
    stats.push_back(probability_of_improvement(rx, ry));
  }
  std::sort(stats.begin(), stats.end());
  return {quantile(stats, 0.025), quantile(stats, 0.975)};
}

std::pair<double, double> interquartile_mean_ci(const std::vector<std::vector<double>>& strata, int resamples,
                                                std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> stats;
  for (int b = 0; b < resamples; ++b) {
    std::vector<double> pooled;
    for (const auto& s : strata)
      if (!s.empty())
        for (double v : resample(s, rng)) pooled.push_back(v);
    if (pooled.empty()) return {std::nan(""), std::nan("")};
    stats.push_back(interquartile_mean(pooled));
  }
  std::sort(stats.begin(), stats.end());
  return {quantile(stats, 0.025), quantile(stats, 0.975)};
}

namespace {
// Mean over the curves at each grid point, skipping those without a value there yet.
std::vector<double> mean_curve(const std::vector<const std::vector<double>*>& curves, std::size_t n) {
  std::vector<double> out(n, std::nan(""));
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0;
    int used = 0;
    for (const auto* c : curves)
      if (!std::isnan((*c)[i])) {
        sum += (*c)[i];
        ++used;
      }
    if (used) out[i] = sum / used;
  }
  return out;
}
std::vector<const std::vector<double>*> pick(const std::vector<std::vector<double>>& curves,
                                             std::mt19937_64* rng) {
  std::vector<const std::vector<double>*> out;
  for (std::size_t i = 0; i < curves.size(); ++i) out.push_back(&curves[rng ? (*rng)() % curves.size() : i]);
  return out;
}
}  // namespace

CurveBand bootstrap_band(const std::vector<std::vector<double>>& curves, int resamples, std::uint64_t seed,
                         double level) {
  CurveBand band;
  if (curves.empty()) return band;
  const std::size_t n = curves.front().size();
  band.mean = mean_curve(pick(curves, nullptr), n);
  std::mt19937_64 rng(seed);
  std::vector<std::vector<double>> at(n);
  for (int b = 0; b < resamples; ++b) {
    auto m = mean_curve(pick(curves, &rng), n);
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isnan(m[i])) at[i].push_back(m[i]);
  }
  const double alpha = (1.0 - level) / 2.0;
  for (std::size_t i = 0; i < n; ++i) {
    std::sort(at[i].begin(), at[i].end());
    band.low.push_back(quantile(at[i], alpha));
    band.high.push_back(quantile(at[i], 1.0 - alpha));
  }
  return band;
}

namespace {
// The first grid step at which `curve` reaches `target` (+infinity: never). "Reaches" allows for
// the last bits of a mean's summation order: SAC's curve on its own final plateau reaches it.
double first_reach(const std::vector<double>& grid, const std::vector<double>& curve, double target) {
  const double slack = 1e-12 * std::max(1.0, std::fabs(target));
  for (std::size_t i = 0; i < grid.size(); ++i)
    if (!std::isnan(curve[i]) && curve[i] >= target - slack) return grid[i];
  return std::numeric_limits<double>::infinity();
}
}  // namespace

SampleEfficiency sample_efficiency(const std::vector<double>& grid,
                                   const std::vector<std::vector<double>>& sac,
                                   const std::vector<std::vector<double>>& ours, int resamples,
                                   std::uint64_t seed) {
  SampleEfficiency out;
  if (grid.empty() || sac.empty() || ours.empty()) {
    out.target = out.step = out.fraction = out.low = out.high = std::nan("");
    return out;
  }
  const std::size_t n = grid.size();
  const double budget = grid.back();
  const std::vector<double> sac_mean = mean_curve(pick(sac, nullptr), n);
  out.target = sac_mean.back();
  out.step = first_reach(grid, mean_curve(pick(ours, nullptr), n), out.target);
  out.reached = std::isfinite(out.step);
  out.fraction = out.step / budget;
  // Reading 2 divides by SAC's own first step at its final value (its smoothed curve may pass
  // it before the end); undefined when SAC is there from step 0 or never.
  auto of_sac = [](double ours_step, double sac_step) {
    return sac_step > 0 && std::isfinite(sac_step) ? ours_step / sac_step : std::nan("");
  };
  out.sac_step = first_reach(grid, sac_mean, out.target);
  out.of_sac_step = of_sac(out.step, out.sac_step);
  if (!out.reached) out.step = out.fraction = out.of_sac_step = std::nan("");
  std::mt19937_64 rng(seed);
  std::vector<double> stats, stats_of_sac;
  int reached = 0;
  for (int b = 0; b < resamples; ++b) {
    const std::vector<double> sac_b = mean_curve(pick(sac, &rng), n);
    double target = sac_b.back();
    double step = first_reach(grid, mean_curve(pick(ours, &rng), n), target);
    reached += std::isfinite(step);
    stats.push_back(step / budget);
    const double r = of_sac(step, first_reach(grid, sac_b, target));
    if (!std::isnan(r)) stats_of_sac.push_back(r);
  }
  std::sort(stats.begin(), stats.end());
  std::sort(stats_of_sac.begin(), stats_of_sac.end());
  out.reached_share = static_cast<double>(reached) / resamples;
  out.low = quantile(stats, 0.025);
  out.high = quantile(stats, 0.975);
  out.of_sac_low = stats_of_sac.empty() ? std::nan("") : quantile(stats_of_sac, 0.025);
  out.of_sac_high = stats_of_sac.empty() ? std::nan("") : quantile(stats_of_sac, 0.975);
  return out;
}

json paper_cell(const json& paper, const std::string& table, const std::string& row,
                const std::string& task) {
  if (!paper.is_object() || !paper.contains(table)) return nullptr;
  const json& t = paper[table];
  if (!t.contains(row) || !t[row].contains(task)) return nullptr;
  return t[row][task];
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json score_matrices(const std::vector<RunRecord>& runs, const std::string& score) {
  std::set<std::string> tasks;
  std::map<std::string, std::map<int, std::map<std::string, double>>> by_method;  // method -> seed -> task
  for (const auto& r : runs) {
    if (!r.eval.contains("aggregate")) continue;
    const json& value = r.eval["aggregate"].value(score, json());
    if (!value.is_number()) throw UserError(r.dir + "/eval.json: no number at /aggregate/" + score);
    tasks.insert(r.task);
    by_method[r.method][r.seed][r.task] = value.get<double>();
  }
  json out = {{"score", score},
              {"tasks", std::vector<std::string>(tasks.begin(), tasks.end())},
              {"methods", json::object()}};
  for (const auto& [method, seeds] : by_method) {
    json matrix = json::array(), seed_list = json::array();
    for (const auto& [seed, per_task] : seeds) {
      json row = json::array();
      for (const auto& task : tasks) {
        auto it = per_task.find(task);
        row.push_back(it == per_task.end() ? json(nullptr) : json(it->second));
      }
      matrix.push_back(row);
      seed_list.push_back(seed);
    }
    out["methods"][method] = {{"seeds", seed_list}, {"matrix", matrix}};
  }
  return out;
}

std::string score_matrices_csv(const json& scores) {
  std::string text = "method,seed";
  for (const auto& t : scores["tasks"]) text += "," + t.get<std::string>();
  text += "\n";
  for (auto it = scores["methods"].begin(); it != scores["methods"].end(); ++it) {
    const json& m = it.value();
    for (std::size_t r = 0; r < m["matrix"].size(); ++r) {
      text += it.key() + "," + std::to_string(m["seeds"][r].get<int>());
      for (const auto& v : m["matrix"][r])
        text += "," + (v.is_null() ? std::string() : format_number(v.get<double>()));
      text += "\n";
    }
  }
  return text;
}

std::string table_of(const RunRecord& run, const SiteLayout& layout) {
  return run.paper_table.empty() ? layout.main_table : run.paper_table;
}

json build_report(const std::vector<RunRecord>& runs, const json& paper, const SiteLayout& layout) {
  std::map<std::pair<std::string, std::string>, std::vector<const RunRecord*>> cells;
  for (const auto& r : runs) cells[{r.task, r.method}].push_back(&r);
  json report = {{"cells", json::array()}, {"overall", json::array()}};
  std::map<std::string, std::vector<std::vector<double>>> per_method_strata;
  for (const auto& [key, group] : cells) {
    std::vector<double> success, returns;
    std::vector<double> durations;
    std::vector<int> seeds;
    int without_eval = 0;
    for (const RunRecord* r : group) {
      seeds.push_back(r->seed);
      if (!r->eval.contains("aggregate")) {
        ++without_eval;
        continue;
      }
      success.push_back(100.0 * r->eval["aggregate"]["success_rate"].get<double>());
      returns.push_back(r->eval["aggregate"].value("return_mean", 0.0));
      for (const auto& e : r->eval["episodes"])
        if (e.value("success", false)) durations.push_back(e["duration_s"].get<double>());
    }
    json cell = {{"task", key.first},
                 {"method", key.second},
                 {"runs", group.size()},
                 {"runs_without_eval", without_eval},
                 {"seeds", seeds}};
    cell["success_rate_per_run"] = success;
    cell["success_rate_mean"] = number_or_null(mean_of(success));
    auto ci = success.empty() ? std::pair<double, double>{std::nan(""), std::nan("")}
                              : stratified_bootstrap_ci({success});
    cell["success_rate_ci95"] = {number_or_null(ci.first), number_or_null(ci.second)};
    cell["success_rate_iqm"] = number_or_null(interquartile_mean(success));
    cell["return_mean"] = number_or_null(mean_of(returns));
    cell["duration_episodes"] = durations.size();
    cell["duration_mean_s"] = number_or_null(mean_of(durations));
    cell["duration_sd_s"] = durations.empty() ? json(nullptr) : json(sample_sd(durations));
    const RunRecord* first = group.front();
    const std::string table = table_of(*first, layout);
    const SiteLayout::Table* in_layout = layout.table(table);
    cell["paper_table"] = table;
    cell["paper_success_rate"] = paper_cell(paper, table, first->paper_row, first->paper_task);
    cell["paper_duration_s"] =
        in_layout && !in_layout->durations_key.empty()
            ? paper_cell(paper, in_layout->durations_key, first->paper_row, first->paper_task)
            : json(nullptr);
    report["cells"].push_back(cell);
    if (!success.empty()) per_method_strata[key.second].push_back(success);
  }
  for (const auto& [method, strata] : per_method_strata) {
    if (strata.size() < 2) continue;  // one task: the cell already says it all
    std::vector<double> means, all;
    for (const auto& s : strata) {
      means.push_back(mean_of(s));
      all.insert(all.end(), s.begin(), s.end());
    }
    auto ci = stratified_bootstrap_ci(strata);
    report["overall"].push_back({{"method", method},
                                 {"tasks", strata.size()},
                                 {"success_rate_mean", mean_of(means)},
                                 {"success_rate_ci95", {ci.first, ci.second}},
                                 {"success_rate_iqm", interquartile_mean(all)}});
  }
  // The test episodes recorded as MP4 (eval.videos), for the report to link.
  json videos = json::array();
  for (const auto& r : runs) {
    if (!r.eval.is_object()) continue;  // not evaluated (yet, or a pruned trial's run)
    for (const auto& e : r.eval.value("episodes", json::array()))
      if (e.contains("video"))
        videos.push_back({{"task", r.task},
                          {"method", r.method},
                          {"seed", r.seed},
                          {"episode", e["index"]},
                          {"flow", e["flow"]},
                          {"outcome", e["outcome"]},
                          {"file", (std::filesystem::path(r.dir) / e["video"].get<std::string>()).string()}});
  }
  if (!videos.empty()) report["videos"] = videos;
  return report;
}

namespace {
std::string fmt(const json& v, int decimals) {
  if (v.is_null()) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v.get<double>());
  return buf;
}
std::string fmt_ci(const json& ci) {
  if (!ci.is_array() || ci[0].is_null()) return "–";
  return "[" + fmt(ci[0], 1) + ", " + fmt(ci[1], 1) + "]";
}
std::string fmt_duration(const json& mean, const json& sd) {
  if (mean.is_null()) return "–";
  return fmt(mean, 2) + " ± " + fmt(sd, 2);
}
std::string fmt_paper_duration(const json& d) {
  if (!d.is_array()) return "–";
  return fmt(d[0], 2) + " ± " + fmt(d[1], 2);
}
// Task and method names come from manifests and from other people's ledgers: in a LaTeX table
// they are text, never commands (\input, \write18), and in a markdown table one cell on one line.
std::string latex_escape(const std::string& s) {
  std::string out;
  for (char c : one_line(s, 1000)) {
    if (c == '\\')
      out += "\\textbackslash{}";
    else if (c == '^')
      out += "\\textasciicircum{}";
    else if (c == '~')
      out += "\\textasciitilde{}";
    else if (std::string_view("_%&#{}$").find(c) != std::string_view::npos)
      out += std::string("\\") + c;
    else
      out += c;
  }
  return out;
}
std::string md_cell(const std::string& s) {
  std::string out;
  for (char c : one_line(s, 1000)) {
    if (c == '|')
      out += "\\|";
    else if (c == '<')
      out += "&lt;";
    else
      out += c;
  }
  return out;
}
std::string csv_field(const std::string& text) {
  const std::string s = one_line(text, 1000);
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}
}  // namespace

std::string render_report(const json& report, const std::string& format) {
  std::ostringstream out;
  const json& cells = report["cells"];
  if (format == "json") return report.dump(2) + "\n";
  if (format == "csv") {
    out << "task,method,runs,success_rate_mean,ci95_low,ci95_high,success_rate_iqm,"
           "duration_mean_s,duration_sd_s,return_mean,paper_success_rate,paper_duration_mean_s,paper_"
           "duration_sd_s\n";
    auto num = [](const json& v) { return v.is_null() ? std::string() : format_number(v.get<double>()); };
    for (const auto& c : cells) {
      json pd = c["paper_duration_s"];
      out << csv_field(c["task"]) << "," << csv_field(c["method"]) << "," << c["runs"].get<int>() << ","
          << num(c["success_rate_mean"]) << "," << num(c["success_rate_ci95"][0]) << ","
          << num(c["success_rate_ci95"][1]) << "," << num(c["success_rate_iqm"]) << ","
          << num(c["duration_mean_s"]) << "," << num(c["duration_sd_s"]) << "," << num(c["return_mean"])
          << "," << num(c["paper_success_rate"]) << "," << (pd.is_array() ? num(pd[0]) : "") << ","
          << (pd.is_array() ? num(pd[1]) : "") << "\n";
    }
    return out.str();
  }
  if (format == "latex") {
    out << "\\begin{tabular}{llrrcrcrc}\n\\hline\n"
        << "Task & Method & Runs & Success (\\%) & 95\\% CI & IQM & Duration (s) & Paper (\\%) & Paper "
           "duration (s) \\\\\n\\hline\n";
    for (const auto& c : cells) {
      std::string d = fmt_duration(c["duration_mean_s"], c["duration_sd_s"]);
      std::string pd = fmt_paper_duration(c["paper_duration_s"]);
      auto tex = [](std::string s) {
        auto pos = s.find("±");
        if (pos != std::string::npos) s.replace(pos, std::string("±").size(), "$\\pm$");
        return s == "–" ? std::string("--") : s;
      };
      std::string ci = fmt_ci(c["success_rate_ci95"]);
      out << latex_escape(c["task"]) << " & " << latex_escape(c["method"]) << " & " << c["runs"].get<int>()
          << " & " << tex(fmt(c["success_rate_mean"], 1)) << " & " << tex(ci) << " & "
          << tex(fmt(c["success_rate_iqm"], 1)) << " & " << tex(d) << " & "
          << tex(fmt(c["paper_success_rate"], 0)) << " & " << tex(pd) << " \\\\\n";
    }
    out << "\\hline\n\\end{tabular}\n";
    return out.str();
  }
  // markdown
  out << "| task | method | runs | success % | 95% CI | IQM | duration s (successes) | return | paper "
         "success % | paper duration s |\n"
      << "|---|---|---:|---:|---|---:|---|---:|---:|---|\n";
  for (const auto& c : cells) {
    std::string runs = std::to_string(c["runs"].get<int>());
    if (c["runs_without_eval"].get<int>() > 0)
      runs += " (" + std::to_string(c["runs_without_eval"].get<int>()) + " not evaluated)";
    out << "| " << md_cell(c["task"]) << " | " << md_cell(c["method"]) << " | " << runs << " | "
        << fmt(c["success_rate_mean"], 1) << " | " << fmt_ci(c["success_rate_ci95"]) << " | "
        << fmt(c["success_rate_iqm"], 1) << " | " << fmt_duration(c["duration_mean_s"], c["duration_sd_s"])
        << " | " << fmt(c["return_mean"], 2) << " | " << fmt(c["paper_success_rate"], 0) << " | "
        << fmt_paper_duration(c["paper_duration_s"]) << " |\n";
  }
  if (!report["overall"].empty()) {
    out << "\n| method | tasks | mean success % over tasks | 95% stratified-bootstrap CI | IQM "
           "|\n|---|---:|---:|---|---:|\n";
    for (const auto& o : report["overall"])
      out << "| " << md_cell(o["method"]) << " | " << o["tasks"].get<int>() << " | "
          << fmt(o["success_rate_mean"], 1) << " | " << fmt_ci(o["success_rate_ci95"]) << " | "
          << fmt(o["success_rate_iqm"], 1) << " |\n";
  }
  if (report.contains("videos")) {
    out << "\nTest videos (eval.videos):\n\n";
    for (const auto& v : report["videos"])
      out << "- " << md_cell(v["task"]) << " / " << md_cell(v["method"]) << ", seed " << v["seed"].get<int>()
          << ": [episode " << v["episode"].get<int>() << " (flow " << v["flow"].get<int>() << ", "
          << md_cell(v["outcome"]) << ")](" << one_line(v["file"], 4096) << ")\n";
  }
  return out.str();
}

std::string find_share_file(const std::string& name, const char* env_var) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv(env_var)) candidates.push_back(env);
  // Beside the executable (share/priorlab in an install and in the build tree), then the build's.
  candidates.push_back((fs::path(installation_prefix()) / PRIORLAB_INSTALL_SHARE_DIR / name).string());
  candidates.push_back(std::string(PRIORLAB_BUILD_PLUGIN_DIR) + "/../../../share/priorlab/" + name);
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::exists(c, ec)) return c;
  }
  return "";
}

json load_paper_results(const std::string& explicit_file) {
  if (!explicit_file.empty()) return read_json_file(explicit_file);
  const std::string file = find_share_file("paper_results.json", "PRIORLAB_PAPER_RESULTS");
  return file.empty() ? json::object() : read_json_file(file);
}

}  // namespace priorlab
