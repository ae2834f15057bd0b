// The results site's numbers: every table, figure, aggregate and claim of a layout computed once
// from the runs and the ledger's stage records into results.json (the figures are drawn here,
// since they need the runs' curves; results.json names them). site_render.cpp writes the page
// from results.json alone. Each cell reports the paper's protocol (the best-return policy of the
// run with the best training score, its test episodes, a Wilson interval) and the robust one
// (every seed's policy, a bootstrap interval over seeds).
#include <algorithm>
#include <climits>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "records/ledger.h"
#include "records/records.h"
#include "reporting/plots.h"
#include "reporting/report_site.h"
#include "reporting/site_internal.h"

namespace priorlab {
namespace fs = std::filesystem;
using site::ci_json;
using site::fmt;

namespace site {

std::string fmt(double v, int decimals) {
  if (std::isnan(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string interval(double lo, double hi, int decimals) {
  return "[" + fmt(lo, decimals) + ", " + (std::isinf(hi) ? std::string("not reached") : fmt(hi, decimals)) +
         "]";
}

std::string join(const json& items, const char* separator) {
  std::string out;
  for (const auto& x : items)
    out += (out.empty() ? "" : separator) + (x.is_string() ? x.get<std::string>() : x.dump());
  return out;
}

std::string utc_text(long t) {
  if (t < 0) return "–";
  std::time_t tt = static_cast<std::time_t>(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M", &tm);
  return buf;
}

json ci_json(std::pair<double, double> ci) {
  if (std::isnan(ci.first) || std::isnan(ci.second)) return nullptr;
  return {number_or_null(ci.first), number_or_null(ci.second)};
}

std::pair<double, double> ci_of_json(const json& ci) {
  if (!ci.is_array() || ci.size() != 2) return {std::nan(""), std::nan("")};
  auto end = [](const json& v) { return v.is_number() ? v.get<double>() : INFINITY; };
  return {end(ci[0]), end(ci[1])};
}

}  // namespace site

namespace {

// A bootstrap over one seed is that seed's number: an interval of width zero that "separates"
// from anything. A verdict over seeds needs at least this many seeds on each side (BC, one policy
// per task, is judged by the paper-protocol verdict alone).
constexpr std::size_t kMinSeedsForAVerdict = 2;

double json_number(const json& v) { return v.is_number() ? v.get<double>() : std::nan(""); }

long parse_time(const std::string& iso) {
  std::tm tm{};
  if (iso.size() < 19 || !strptime(iso.c_str(), "%Y-%m-%dT%H:%M:%S", &tm)) return -1;
  return static_cast<long>(timegm(&tm));
}

std::string stage_text(const json& st, const char* key) {
  return st.contains(key) && st[key].is_string() ? st[key].get<std::string>() : std::string();
}

int stage_threads(const json& st) {
  return st.contains("threads") && st["threads"].is_number_integer() ? std::max(1, st["threads"].get<int>())
                                                                     : 1;
}

// A run's training as updates.csv saw it: the last row's step and the sum of the rows' wall_s
// (each row's time since the one before). Unlike the train stage's provenance, whose "started"
// is its last resume's, the rows span every segment of a resumed run. Zeros without rows.
// Where the rows have the time split (docs/run_folder.md), the seconds in the agent's updates and
// the wall seconds of those rows, from the second row on (the first holds the warm-up).
struct TrainingTime {
  double steps = 0, seconds = 0;
  double update_seconds = 0, split_seconds = 0;
};

TrainingTime training_time(const std::string& run_dir) {
  TrainingTime t;
  std::map<double, double> update;
  for (const auto& [step, u] : updates_column(run_dir, "update_s")) update[step] = u;
  bool first = true;
  for (const auto& [step, wall] : updates_column(run_dir, "wall_s")) {
    t.steps = step;
    t.seconds += wall;
    auto u = update.find(step);
    if (!first && u != update.end()) {
      t.update_seconds += u->second;
      t.split_seconds += wall;
    }
    first = false;
  }
  return t;
}

// CPU-seconds of a provenance's stages: wall time times the threads each ran with. The train
// stage counts at least `train_seconds` (training_time's, which a resume does not cut short).
double cpu_seconds(const json& provenance, double train_seconds = 0) {
  double total = 0;
  const json stages = provenance.value("stages", json::object());  // items() of a temporary would dangle
  for (const auto& [kind, st] : stages.items()) {
    long a = parse_time(stage_text(st, "started")), b = parse_time(stage_text(st, "ended"));
    double seconds = a >= 0 && b >= a ? static_cast<double>(b - a) : 0.0;
    if (kind == "train") seconds = std::max(seconds, train_seconds);
    total += seconds * stage_threads(st);
  }
  return total;
}

// Calendar bounds of a provenance's stages ([earliest start, latest end], -1 when unknown).
void widen_span(const json& provenance, long& first, long& last) {
  const json stages = provenance.value("stages", json::object());
  for (const auto& [kind, st] : stages.items()) {
    long a = parse_time(stage_text(st, "started")), b = parse_time(stage_text(st, "ended"));
    if (a >= 0 && (first < 0 || a < first)) first = a;
    if (b >= 0 && b > last) last = b;
  }
}

std::string machine_of(const json& provenance) {
  std::string host = provenance.value("host", std::string());
  if (provenance.contains("machine"))
    host += " (" + provenance["machine"].value("cpu", std::string()) + ", " +
            std::to_string(provenance["machine"].value("cores", 0)) + " cores)";
  return host;
}

// The machine class a run's numbers and speed belong to: the CPU's vector extensions (from the
// flags provenance records keep) and the kernels its train stage dispatched to
// (docs/portability.md). Records made before either was kept say so.
std::string machine_class_of(const json& provenance) {
  std::string hardware = "not recorded";
  const json machine = provenance.value("machine", json::object());
  if (machine.contains("cpu_flags") && machine["cpu_flags"].is_array()) {
    auto has = [&](const char* f) {
      for (const auto& x : machine["cpu_flags"])
        if (x.is_string() && x.get<std::string>() == f) return true;
      return false;
    };
    hardware = has("avx512f") ? (has("avx512_bf16") ? "AVX-512 BF16" : "AVX-512")
               : has("avx2")  ? "AVX2"
                              : "no AVX2";
  }
  const json train = provenance.value("stages", json::object()).value("train", json::object());
  const json kernels = train.value("kernels", json::object());
  const std::string mode = train.value("compute", json::object()).value("kernels", std::string("native"));
  if (!kernels.contains("class") && hardware == "not recorded")
    return "not recorded (runs before 2026-12-21)";
  return hardware + ", " + mode + " kernels " + kernels.value("class", std::string("not recorded"));
}

// What the site needs of a run beyond its RunRecord.
struct RunInfo {
  const RunRecord* record = nullptr;
  double train_score = std::nan("");  // best.json's score, else the last 20 training returns' mean
  int successes = 0, episodes = 0;
  bool evaluated = false;
  double success_percent = std::nan("");
  std::vector<double> durations;        // of successful test episodes
  int collisions = 0;                   // test episodes that ended in a collision
  std::map<std::string, int> outcomes;  // test episodes by how they ended
  std::vector<double> collision_times;  // seconds into the episode of each collision
  json provenance;
  TrainingTime training;  // from updates.csv
};

double training_score(const RunRecord& r) {
  std::error_code ec;
  for (const fs::path& f : {fs::path(r.dir) / "best.json", fs::path(r.dir) / "best" / "best.json"})
    if (fs::exists(f, ec)) return json_number(read_json_file(f.string()).value("score", json()));
  auto points = metrics_points(r.dir, false);
  if (points.empty()) return std::nan("");
  double sum = 0;
  std::size_t n = std::min<std::size_t>(20, points.size());
  for (std::size_t i = points.size() - n; i < points.size(); ++i) sum += points[i].second;
  return sum / static_cast<double>(n);
}

RunInfo info_of(const RunRecord& r) {
  RunInfo info;
  info.record = &r;
  info.train_score = training_score(r);
  if (r.eval.contains("aggregate")) {
    info.evaluated = true;
    const json episodes = r.eval.value("episodes", json::array());
    for (const auto& e : episodes) {
      if (e.value("success", false)) info.durations.push_back(e.value("duration_s", 0.0));
      const std::string outcome =
          e.value("outcome", std::string(e.value("success", false) ? "success" : "failure"));
      ++info.outcomes[outcome];
      if (outcome == "collision") {
        ++info.collisions;
        info.collision_times.push_back(e.value("duration_s", 0.0));
      }
    }
    info.episodes = r.eval["aggregate"].value("episodes", static_cast<int>(episodes.size()));
    info.successes = r.eval["aggregate"].value("successes", static_cast<int>(info.durations.size()));
    info.success_percent = 100.0 * r.eval["aggregate"].value("success_rate", 0.0);
  }
  std::error_code ec;
  if (fs::exists(fs::path(r.dir) / "provenance.json", ec))
    info.provenance = read_json_file((fs::path(r.dir) / "provenance.json").string());
  info.training = training_time(r.dir);
  return info;
}

// Every record.json under the ledgers' stages folders (demonstrations and priors).
std::vector<json> read_stage_records(const std::vector<std::string>& dirs) {
  std::vector<json> records;
  for (const auto& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (is_partial_record(e.path())) continue;
      fs::path rec = e.path() / "record.json";
      if (fs::exists(rec, ec)) records.push_back(read_json_file(rec.string()));
    }
  }
  return records;
}

// A run whose policy took no environment steps (BC: the prior's mean; its config says train.steps 1).
bool takes_no_environment_steps(const json& config) {
  const json train = config.value("train", json::object());
  return train.contains("steps") && train["steps"].is_number() && train["steps"].get<double>() <= 1;
}

// The run's train stage key (provenance.json), else its folder: runs sharing one trained one policy.
std::string train_key_of(const RunInfo& r) {
  const json stages =
      r.provenance.is_object() ? r.provenance.value("stages", json::object()) : json::object();
  const json train = stages.is_object() ? stages.value("train", json::object()) : json::object();
  const std::string key = train.is_object() ? train.value("key", std::string()) : std::string();
  return key.empty() ? r.record->dir : key;
}

// A cell whose runs are test draws of fewer policies than it has runs, or of a policy fitted
// without environment steps, whose seed draws only the test traffic (BC, even with one draw): no
// seeds verdict.
bool draws_of_one_policy(const json& c) {
  if (c.is_null() || !c.contains("policies")) return false;
  return c.value("stepless", false) ||
         c["policies"].get<std::size_t>() < c.value("success_per_seed", json::array()).size();
}

// The paper's protocol: of the evaluated runs, the one whose training score is best (never a
// test number); ties to the lower seed.
const RunInfo* protocol_run(const std::vector<const RunInfo*>& runs) {
  const RunInfo* best = nullptr;
  for (const RunInfo* r : runs) {
    if (!r->evaluated) continue;
    double s = std::isnan(r->train_score) ? -INFINITY : r->train_score;
    double b = best ? (std::isnan(best->train_score) ? -INFINITY : best->train_score) : 0;
    if (!best || s > b || (s == b && r->record->seed < best->record->seed)) best = r;
  }
  return best;
}

using CellKey = std::tuple<std::string, std::string, std::string>;  // table, row, task
using Cells = std::map<CellKey, std::vector<const RunInfo*>>;

json protocol_json(const RunInfo& best) {
  auto w = wilson_interval(best.successes, best.episodes);
  return {{"seed", best.record->seed},
          {"run", fs::path(best.record->dir).filename().string()},
          {"train_score", number_or_null(best.train_score)},
          {"policy", best.record->eval.value("policy", std::string("final"))},
          {"policy_step", best.record->eval.value("policy_step", 0L)},
          {"successes", best.successes},
          {"episodes", best.episodes},
          {"success", 100.0 * best.successes / std::max(1, best.episodes)},
          {"wilson95", {100.0 * w.first, 100.0 * w.second}},
          {"duration_mean_s", best.durations.empty() ? json(nullptr) : json(mean_of(best.durations))},
          {"duration_sd_s", best.durations.size() < 2 ? json(nullptr) : json(sample_sd(best.durations))}};
}

// One cell's numbers: its runs over seeds, its paper-protocol run, the paper's number beside.
json cell_json(const std::vector<const RunInfo*>& runs, const json& paper, const SiteLayout::Table& table,
               const std::string& row, const std::string& task) {
  json out = {{"table", table.key}, {"row", row}, {"task", task}, {"runs", runs.size()}};
  std::vector<double> per_seed, durations;
  std::vector<int> seeds;
  // Runs that share a train key are test draws of one policy (BC: the prior's mean, whatever
  // the seed), not seeds of a method: the page counts both.
  std::set<std::string> train_keys;
  bool stepless = !runs.empty();  // every run fitted without environment steps (BC)
  for (const RunInfo* r : runs) {
    if (!r->evaluated) continue;
    train_keys.insert(train_key_of(*r));
    stepless = stepless && takes_no_environment_steps(r->record->config);
    per_seed.push_back(r->success_percent);
    seeds.push_back(r->record->seed);
    durations.insert(durations.end(), r->durations.begin(), r->durations.end());
  }
  out["seeds"] = seeds;
  out["policies"] = train_keys.size();
  out["stepless"] = stepless && !per_seed.empty();
  out["success_per_seed"] = per_seed;
  out["seeds_mean"] = per_seed.empty() ? json(nullptr) : json(mean_of(per_seed));
  if (!per_seed.empty()) {
    auto ci = stratified_bootstrap_ci({per_seed});
    out["seeds_ci95"] = {ci.first, ci.second};
  }
  out["seeds_duration_mean_s"] = durations.empty() ? json(nullptr) : json(mean_of(durations));
  out["seeds_duration_sd_s"] = durations.size() < 2 ? json(nullptr) : json(sample_sd(durations));
  if (const RunInfo* best = protocol_run(runs)) out["protocol"] = protocol_json(*best);
  out["paper"] = paper_cell(paper, table.key, row, task);
  if (!table.durations_key.empty())
    out["paper_duration_s"] = paper_cell(paper, table.durations_key, row, task);
  return out;
}

// The clock of a task: the step its first evaluated run's test episodes record (0.1 s when no
// run records one). Demonstrations and probe episodes were driven in the same environment.
double step_seconds_of(const std::vector<RunInfo>& infos, const std::string& task) {
  for (const auto& info : infos)
    if (info.evaluated &&
        (info.record->paper_task.empty() ? info.record->task : info.record->paper_task) == task &&
        info.record->eval.contains("step_seconds"))
      return info.record->eval["step_seconds"].get<double>();
  return 0.1;
}

// The expert's own time per task: the successful demonstrations' lengths (the ledger's demos
// records keep them since 2026-12-23) times the step the task's test episodes record, from the
// record with the most episodes when a task has several (they are the same 40 under two keys).
std::map<std::string, std::vector<double>> demonstration_durations(const std::vector<json>& stage_records,
                                                                   const std::vector<RunInfo>& infos) {
  std::map<std::string, std::vector<double>> out;
  for (const json& record : stage_records) {
    if (record.value("kind", std::string()) != "demos" || !record.contains("episodes")) continue;
    const std::string task = record.value("config", json::object()).value("task", std::string());
    const double step = step_seconds_of(infos, task);
    std::vector<double> seconds;
    for (const auto& e : record["episodes"])
      if (e.value("success", true)) seconds.push_back(step * e.value("length", 0.0));
    if (seconds.size() > out[task].size()) out[task] = seconds;
  }
  return out;
}

// What every computation reads: the layout, the runs and their cells (each cell's numbers
// computed once, a bootstrap each), the ledger's stage records, and results.json being filled.
struct SiteData {
  SiteData(const SiteLayout& layout, const json& paper, const SiteOptions& options)
      : L(layout), paper(paper), options(options) {}
  const SiteLayout& L;
  const json& paper;
  const SiteOptions& options;
  std::vector<RunInfo> infos;
  Cells cells;
  std::map<CellKey, json> numbers;
  std::vector<json> stage_records;
  std::map<std::string, std::vector<double>> demo_durations;  // the expert's time per task
  std::vector<const RunInfo*> distinct_runs;                  // each run folder once
  json out = {{"tables", json::object()}, {"figures", json::array()}};

  json numbers_of(const std::string& table, const std::string& row, const std::string& task) const {
    auto it = numbers.find({table, row, task});
    return it == numbers.end() ? json(nullptr) : it->second;
  }
  json main_numbers(const std::string& row, const std::string& task) const {
    return numbers_of(L.main_table, row, task);
  }
  std::vector<const RunInfo*> runs_of(const std::string& table, const std::string& row,
                                      const std::string& task) const {
    auto it = cells.find({table, row, task});
    return it == cells.end() ? std::vector<const RunInfo*>{} : it->second;
  }
  std::string figure(const std::string& name) const {
    return (fs::path(options.dir) / "figures" / name).string();
  }
  void add_figure(const std::string& file) { out["figures"].push_back(file); }
};

// The page's first lines: what the site holds (runs, budgets, machines, commits, CPU-hours).
void compute_header(SiteData& s) {
  std::set<std::string> hosts, commits, classes, dirs;
  std::set<long> budgets;
  bool stepless = false;  // BC: the prior's mean, no environment steps
  double cpu = 0;
  for (const auto& info : s.infos) {
    if (!dirs.insert(fs::weakly_canonical(info.record->dir).string()).second) continue;
    s.distinct_runs.push_back(&info);
    const long steps = info.record->config.value("train", json::object()).value("steps", 0L);
    if (steps > 1) budgets.insert(steps);
    stepless = stepless || takes_no_environment_steps(info.record->config);
    if (info.provenance.is_object()) {
      hosts.insert(machine_of(info.provenance));
      classes.insert(machine_class_of(info.provenance));
      commits.insert(
          info.provenance.value("git", json::object()).value("commit", std::string()).substr(0, 10));
      cpu += cpu_seconds(info.provenance, info.training.seconds);
    }
  }
  for (const json& record : s.stage_records) cpu += cpu_seconds(record.value("provenance", json::object()));
  s.out["header"] = {{"entries", s.infos.size()}, {"budgets", budgets},         {"stepless", stepless},
                     {"machines", hosts},         {"machine_classes", classes}, {"commits", commits}};
  s.out["runs"] = dirs.size();
  s.out["cpu_hours"] = cpu / 3600.0;
}

// A duration table's companions: the demonstrations' own time and how the test episodes end.
void compute_durations(SiteData& s, const SiteLayout::Table& t) {
  json demos = json::object();
  for (const auto& task : s.L.tasks) {
    auto it = s.demo_durations.find(task.key);
    if (it == s.demo_durations.end() || it->second.empty()) continue;
    demos[task.key] = {{"episodes", it->second.size()},
                       {"duration_mean_s", mean_of(it->second)},
                       {"duration_sd_s", sample_sd(it->second)}};
  }
  s.out["demonstration_durations"] = demos;
  json rows = json::array();
  for (const auto& task : s.L.tasks)
    for (const auto& row : t.rows) {
      std::map<std::string, int> counts;
      std::vector<double> times;
      int episodes = 0;
      for (const RunInfo* r : s.runs_of(t.key, row.key, task.key)) {
        if (!r->evaluated) continue;
        for (const auto& [k, n] : r->outcomes) counts[k] += n;
        times.insert(times.end(), r->collision_times.begin(), r->collision_times.end());
        episodes += r->episodes;
      }
      if (episodes == 0) continue;
      std::sort(times.begin(), times.end());
      auto at = [&](double q) {
        return times[static_cast<std::size_t>(q * static_cast<double>(times.size() - 1) + 0.5)];
      };
      rows.push_back({{"table", t.key},
                      {"task", task.key},
                      {"method", row.key},
                      {"episodes", episodes},
                      {"outcomes", counts},
                      {"collision_median_s", times.empty() ? json(nullptr) : json(at(0.5))},
                      {"collision_quartiles_s", times.empty() ? json(nullptr) : json({at(0.25), at(0.75)})}});
    }
  s.out["outcomes"] = rows;
}

// A table's learning curves, one panel per task: the figure's file, or null without curves.
json compute_table_curves(SiteData& s, const SiteLayout::Table& t, double budget) {
  if (t.figure_file.empty()) return nullptr;
  std::vector<CurvePanel> panels;
  for (const auto& task : s.L.tasks) {
    CurvePanel panel{task.title, "success rate (last 20 episodes)", true, false, {}, budget};
    for (const auto& row : t.rows)
      for (const RunInfo* r : s.runs_of(t.key, row.key, task.key)) {
        auto points = metrics_points(r->record->dir, true, rolling_window_of(r->record->config));
        if (!points.empty() && r->record->config.value("train", json::object()).value("steps", 0) > 1)
          panel.by_method[row.runs_of_method.empty() ? r->record->method : row.runs_of_method].push_back(
              points);
      }
    panels.push_back(panel);
  }
  if (write_curve_panels(s.figure(t.figure_file), panels, s.options.smooth_steps, s.L.colours).empty())
    return nullptr;
  s.add_figure("figures/" + t.figure_file + ".png");
  return "figures/" + t.figure_file + ".png";
}

void compute_tables(SiteData& s) {
  double budget = 0;
  for (long b : s.out["header"]["budgets"]) budget = std::max(budget, static_cast<double>(b));
  s.out["table_figures"] = json::object();
  for (const auto& t : s.L.tables) {
    json cells = json::array();
    for (const auto& row : t.rows)
      for (const auto& task : s.L.tasks) {
        json c = s.numbers_of(t.key, row.key, task.key);
        if (!c.is_null()) cells.push_back(c);
      }
    s.out["tables"][t.key] = cells;
    if (!t.durations_key.empty()) compute_durations(s, t);
    s.out["table_figures"][t.key] = compute_table_curves(s, t, budget);
  }
}

}  // namespace

namespace {

// "What the priors are": each probe's rows (a prior's std on the demonstrations, on its own
// driver's test-flow states and on another driver's, off against on, the held-out NLL) and
// its figure: each prior's std along the episodes of each state set, one panel per set, one line
// per prior, and each prior's mean std on the demonstrations' own states dashed beside it.
std::string draw_prior_probe(SiteData& s, const json& probe, const std::string& task) {
  const auto& rules = s.L.prior_rules;
  const json sets = probe.value("state_sets", json::array());
  if (sets.empty()) return {};
  const std::string base = s.figure("priors_" + task);
  auto demo_level = [&](const std::string& rule) {
    const json dims = probe["rules"][rule]["demo_states"]["dims"];
    double sum = 0;
    for (const auto& d : dims) sum += d["std_mean"].get<double>();
    return dims.empty() ? 0.0 : sum / static_cast<double>(dims.size());
  };
  const double step_seconds = step_seconds_of(s.infos, task);
  for (std::size_t k = 0; k < sets.size(); ++k) {
    std::ostringstream data;
    const std::size_t n = sets[k]["rules"][rules.front().key]["along_episodes"].size();
    for (std::size_t i = 0; i < n; ++i) {
      data << format_number(static_cast<double>(i + 1) * step_seconds);
      for (const auto& rule : rules)
        data << " " << format_number(sets[k]["rules"][rule.key]["along_episodes"][i].get<double>());
      data << " " << sets[k]["rules"][rules.front().key]["episodes_running"][i].get<int>() << "\n";
    }
    write_text_file(base + "_" + std::to_string(k) + ".dat", data.str());
  }
  std::ostringstream gp;
  for (const char* terminal : {"png", "svg"}) {
    gp << (std::string(terminal) == "png" ? "set terminal pngcairo" : "set terminal svg") << " size 760,"
       << 340 * sets.size() + 40 << " font 'sans,10'\nset output " << gp_path(base + "." + terminal)
       << "\nset multiplot layout " << sets.size() << ",1 title "
       << gp_quote("What the priors are: " + s.L.task_title(task))
       << "\nset grid\nset xlabel 'time into the episode (s)'\nset ylabel 'prior std (mean over actions)'\n"
       << "set key below horizontal\n";
    for (std::size_t k = 0; k < sets.size(); ++k) {
      gp << "set title "
         << gp_quote(sets[k].value("name", std::string()) + " (" +
                     sets[k].value("demonstrator", std::string()) + ", " +
                     std::to_string(sets[k]["episodes"].size()) + " test flows)")
         << "\nplot ";
      for (std::size_t r = 0; r < rules.size(); ++r)
        gp << (r ? ", " : "") << gp_path(base + "_" + std::to_string(k) + ".dat") << " using 1:" << r + 2
           << " with lines lw 2 lc rgb '" << rules[r].colour << "' title " << gp_quote(rules[r].key) << ", "
           << format_number(demo_level(rules[r].key)) << " with lines dt 2 lw 1 lc rgb '" << rules[r].colour
           << "' notitle";
      gp << "\n";
    }
    gp << "unset multiplot\n";
  }
  write_text_file(base + ".gp", gp.str());
  run_gnuplot(base + ".gp", base);
  s.add_figure("figures/priors_" + task + ".png");
  return "figures/priors_" + task + ".png";
}

json prior_probe_rows(const SiteData& s, const json& probe) {
  auto stds = [](const json& summary) {
    json v = json::array();
    for (const auto& d : summary["dims"]) v.push_back(d["std_mean"]);
    return v;
  };
  const json sets = probe.value("state_sets", json::array());
  json rows = json::array();
  for (const auto& rule : s.L.prior_rules) {
    if (!probe["rules"].contains(rule.key)) continue;
    const json on = probe["rules"][rule.key]["demo_states"];
    auto set_stds = [&](std::size_t k) {
      return k < sets.size() ? stds(sets[k]["rules"][rule.key]["states"]) : json(nullptr);
    };
    // Off the demonstrations against on them, per action.
    json ratio = nullptr;
    if (sets.size() > 1) {
      ratio = json::array();
      const json off_dims = sets[1]["rules"][rule.key]["states"]["dims"];
      for (std::size_t d = 0; d < off_dims.size() && d < on["dims"].size(); ++d)
        ratio.push_back(off_dims[d]["std_mean"].get<double>() / on["dims"][d]["std_mean"].get<double>());
    }
    rows.push_back(
        {{"rule", rule.key},
         {"demonstrations", stds(on)},
         {"own_driver", set_stds(0)},
         {"off_driver", set_stds(1)},
         {"off_over_on", ratio},
         {"heldout_nll", probe.contains("heldout") ? probe["heldout"]["nll"].value(rule.key, json(nullptr))
                                                   : json(nullptr)}});
  }
  return rows;
}

// The held-out refit's members' NLL by epoch (tools/probe_priors' heldout.curves, from the
// refit's prior_metrics.csv): held-out solid, train dashed, one colour per member. Whether the
// fit's epochs overfit the demonstrations it did not see is what a reader asks of the
// held-out NLL column. Null without curves.
json draw_refit_curves(SiteData& s, const json& probe, const std::string& task) {
  if (!probe.contains("heldout") || !probe["heldout"].contains("curves")) return nullptr;
  const json members = probe["heldout"]["curves"]["members"];
  if (members.empty()) return nullptr;
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  const std::string base = s.figure("priors_" + task + "_refit");
  std::ostringstream data;
  const std::size_t epochs = members[0]["heldout_nll"].size();
  for (std::size_t e = 0; e < epochs; ++e) {
    data << e + 1;
    for (const auto& m : members)
      for (const char* key : {"train_nll", "heldout_nll"})
        data << " " << (e < m[key].size() ? format_number(m[key][e].get<double>()) : std::string("NaN"));
    data << "\n";
  }
  write_text_file(base + ".dat", data.str());
  std::ostringstream gp;
  for (const char* terminal : {"png", "svg"}) {
    gp << (std::string(terminal) == "png" ? "set terminal pngcairo" : "set terminal svg")
       << " size 760,380 font 'sans,10'\nset output " << gp_path(base + "." + terminal) << "\nset title "
       << gp_quote(s.L.task_title(task) + ": the refit on " +
                   std::to_string(probe["heldout"].value("train_demos", 0)) +
                   " demonstrations: NLL by epoch (solid held-out, dashed train)")
       << "\nset grid\nset xlabel 'epoch'\nset ylabel 'NLL (the networks'' own std)'\nset key below "
          "horizontal reverse Left\nplot ";
    for (std::size_t m = 0; m < members.size(); ++m) {
      const std::string colour = kColours[m % (sizeof(kColours) / sizeof(kColours[0]))];
      gp << (m ? ", " : "") << gp_path(base + ".dat") << " using 1:" << 2 * m + 3
         << " with lines lw 2 lc rgb '" << colour << "' title "
         << gp_quote("member " + std::to_string(members[m].value("member", 0))) << ", "
         << gp_path(base + ".dat") << " using 1:" << 2 * m + 2 << " with lines dt 2 lw 1 lc rgb '" << colour
         << "' notitle";
    }
    gp << "\n";
  }
  write_text_file(base + ".gp", gp.str());
  run_gnuplot(base + ".gp", base);
  s.add_figure("figures/priors_" + task + "_refit.png");
  json best_epochs = json::array(), best = json::array(), last = json::array(), last_train = json::array();
  for (const auto& m : members) {
    best_epochs.push_back(m["best_epoch"]);
    best.push_back(m["best_heldout_nll"]);
    last.push_back(m["heldout_nll"].back());
    last_train.push_back(m["train_nll"].back());
  }
  return {{"figure", "figures/priors_" + task + "_refit.png"},
          {"epochs", epochs},
          {"best_epochs", best_epochs},
          {"best_heldout_nll", best},
          {"last_heldout_nll", last},
          {"last_train_nll", last_train}};
}

void compute_prior_probes(SiteData& s) {
  json probes = json::array();
  for (const auto& file : s.options.probe_files) {
    const json probe = read_json_file(file);
    const std::string task = probe.value("task", std::string());
    const std::string figure = s.L.prior_rules.empty() ? std::string() : draw_prior_probe(s, probe, task);
    probes.push_back({{"task", task},
                      {"command", probe.value("command", std::string())},
                      {"rows", prior_probe_rows(s, probe)},
                      {"figure", figure.empty() ? json(nullptr) : json(figure)},
                      {"refit", draw_refit_curves(s, probe, task)}});
  }
  s.out["prior_probes"] = probes;
}

// Fig. 5: speed, acceleration and curvature of one successful test episode, three rows.
void draw_dynamics(const std::string& base, const std::string& title, const json& episode,
                   double step_seconds) {
  const json& d = episode["dynamics"];
  std::ostringstream data;
  const std::size_t n = d["speed"].size();
  for (std::size_t i = 0; i < n; ++i)
    data << format_number(static_cast<double>(i + 1) * step_seconds) << " "
         << format_number(d["speed"][i].get<double>()) << " " << format_number(d["accel"][i].get<double>())
         << " " << format_number(d["curvature"][i].get<double>()) << "\n";
  write_text_file(base + ".dat", data.str());
  std::ostringstream gp;
  for (const char* terminal : {"png", "svg"}) {
    gp << (std::string(terminal) == "png" ? "set terminal pngcairo" : "set terminal svg")
       << " size 700,760 font 'sans,11'\nset output " << gp_path(base + "." + terminal) << "\n"
       << "set multiplot layout 3,1 title " << gp_quote(title) << "\nset grid\nset xlabel 'time (s)'\n";
    const char* columns[] = {"2", "3", "4"};
    const char* labels[] = {"speed (m/s)", "acceleration (m/s^2)", "curvature (1/m)"};
    const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c"};
    for (int k = 0; k < 3; ++k)
      gp << "set ylabel '" << labels[k] << "'\nplot " << gp_path(base + ".dat") << " using 1:" << columns[k]
         << " with lines lw 2 lc rgb '" << colours[k] << "' notitle\n";
    gp << "unset multiplot\n";
  }
  write_text_file(base + ".gp", gp.str());
  run_gnuplot(base + ".gp", base);
}

// The layout's dynamics panels: one successful test episode (the first) of the paper-protocol
// policy of a method and task.
void compute_dynamics(SiteData& s) {
  json panels = json::array();
  for (const auto& panel : s.L.dynamics) {
    json p = {{"letter", panel.letter}, {"caption", panel.caption}};
    const RunInfo* best = protocol_run(s.runs_of(s.L.main_table, panel.method, panel.task));
    const json* episode = nullptr;
    if (best)
      for (const auto& e : best->record->eval["episodes"])
        if (e.value("success", false) && e.contains("dynamics")) {
          episode = &e;
          break;
        }
    if (!episode) {
      p["missing"] = best ? "no successful test episode with dynamics" : "not run";
      panels.push_back(p);
      continue;
    }
    const std::string name = s.L.dynamics_prefix + panel.letter + "_dynamics";
    draw_dynamics(s.figure(name),
                  "(" + panel.letter + ") " + panel.caption + ", seed " + std::to_string(best->record->seed) +
                      ", test flow " + std::to_string(episode->value("flow", -1)),
                  *episode, best->record->eval.value("step_seconds", 0.1));
    p["seed"] = best->record->seed;
    p["flow"] = episode->value("flow", -1);
    p["duration_s"] = episode->value("duration_s", 0.0);
    p["figure"] = "figures/" + name + ".png";
    s.add_figure(p["figure"]);
    panels.push_back(p);
  }
  s.out["dynamics"] = panels;
}

// The headline claim: the share of the baseline's steps ours needs to reach the baseline's
// final training success, read two ways (sample_efficiency in report.h).
void compute_sample_efficiency(SiteData& s) {
  json efficiency = json::array();
  const std::string& baseline = s.L.efficiency_baseline;
  for (const auto& task : s.L.tasks) {
    const auto base_runs = s.runs_of(s.L.main_table, baseline, task.key);
    if (baseline.empty() || base_runs.empty()) continue;
    double budget = 0;
    for (const RunInfo* r : base_runs)
      budget = std::max(
          budget, static_cast<double>(r->record->config.value("train", json::object()).value("steps", 0L)));
    if (budget <= 0) continue;
    const int n = 501;
    std::vector<double> grid(n);
    for (int i = 0; i < n; ++i) grid[i] = budget * i / (n - 1);
    auto curves_of = [&](const std::vector<const RunInfo*>& runs) {
      std::vector<std::vector<double>> out;
      for (const RunInfo* r : runs) {
        auto points = metrics_points(r->record->dir, true, rolling_window_of(r->record->config));
        if (!points.empty())
          out.push_back(ema_smooth(grid, curve_on_grid(points, grid), s.options.smooth_steps));
      }
      return out;
    };
    const auto base = curves_of(base_runs);
    for (const auto& ours : s.L.ours) {
      const auto our_runs = s.runs_of(s.L.main_table, ours, task.key);
      if (our_runs.empty() || base.empty()) continue;
      const auto ours_curves = curves_of(our_runs);
      SampleEfficiency e = sample_efficiency(grid, base, ours_curves, s.options.resamples);
      efficiency.push_back(
          {{"task", task.key},
           {"ours", ours},
           {"baseline", baseline},
           {"sac_final", e.target},
           {"reached", e.reached},
           {"step", e.reached ? json(e.step) : json(nullptr)},
           {"fraction", e.reached ? json(e.fraction) : json(nullptr)},
           {"ci95", {number_or_null(e.low), number_or_null(e.high)}},
           {"reached_share", e.reached_share},
           {"sac_step", number_or_null(e.sac_step)},
           {"of_sac_step", number_or_null(e.of_sac_step)},
           {"of_sac_step_ci95", {number_or_null(e.of_sac_low), number_or_null(e.of_sac_high)}},
           {"of_sac_step_defined", !std::isnan(e.of_sac_low)},
           {"seeds", {{"sac", base.size()}, {"ours", ours_curves.size()}}}});
    }
  }
  s.out["sample_efficiency"] = efficiency;
}

// Every evaluated run's test success of a table's row, per task (the strata of rliable's
// aggregates).
std::vector<std::vector<double>> scores_by_task(const SiteData& s, const std::string& table,
                                                const std::string& row) {
  std::vector<std::vector<double>> by_task;
  for (const auto& task : s.L.tasks) {
    std::vector<double> scores;
    for (const RunInfo* r : s.runs_of(table, row, task.key))
      if (r->evaluated) scores.push_back(r->success_percent);
    by_task.push_back(scores);
  }
  return by_task;
}

// Each ablation pair of a table (a later row against an earlier one) over the tasks it has runs
// on: beyond the paper, rliable's probability of improvement.
void ablation_pairs(SiteData& s, const SiteLayout::Table& t, json& out) {
  std::map<std::string, std::vector<std::vector<double>>> by_row;
  for (const auto& row : t.rows) by_row[row.key] = scores_by_task(s, t.key, row.key);
  for (std::size_t i = t.rows.size(); i-- > 1;)
    for (std::size_t j = i; j-- > 0;) {
      const std::string a = t.rows[i].key, b = t.rows[j].key;
      int tasks = 0;
      for (std::size_t k = 0; k < s.L.tasks.size(); ++k)
        tasks += !by_row[a][k].empty() && !by_row[b][k].empty();
      const double prob = probability_of_improvement(by_row[a], by_row[b]);
      json pair = {
          {"table", t.key}, {"table_short", t.short_name}, {"row", a}, {"against", b}, {"tasks", tasks}};
      pair["probability"] = number_or_null(prob);
      pair["ci95"] = std::isnan(prob)
                         ? json(nullptr)
                         : ci_json(probability_of_improvement_ci(by_row[a], by_row[b], s.options.resamples));
      out.push_back(pair);
    }
}

// rliable's aggregates over the tasks of the main table: probability of improvement of ours
// over each baseline and the IQM of each row; and each ablation table's pairs.
void compute_aggregates(SiteData& s) {
  std::map<std::string, std::vector<std::vector<double>>> by_method;
  for (const auto& row : s.L.main().rows) by_method[row.key] = scores_by_task(s, s.L.main_table, row.key);
  json poi = json::array(), iqm = json::array(), ablation = json::array();
  for (const auto& ours : s.L.ours)
    for (const auto& base : s.L.baselines) {
      double p = probability_of_improvement(by_method[ours], by_method[base]);
      if (std::isnan(p)) continue;
      auto ci = probability_of_improvement_ci(by_method[ours], by_method[base], s.options.resamples);
      poi.push_back(
          {{"ours", ours}, {"baseline", base}, {"probability", p}, {"ci95", {ci.first, ci.second}}});
    }
  for (const auto& row : s.L.main().rows) {
    std::vector<double> pooled;
    int tasks = 0;
    for (const auto& scores : by_method[row.key]) {
      pooled.insert(pooled.end(), scores.begin(), scores.end());
      tasks += !scores.empty();
    }
    if (pooled.empty()) continue;
    auto ci = interquartile_mean_ci(by_method[row.key], s.options.resamples);
    iqm.push_back({{"method", row.key},
                   {"name", row.name},
                   {"tasks", tasks},
                   {"iqm", interquartile_mean(pooled)},
                   {"ci95", {ci.first, ci.second}}});
  }
  for (const auto& t : s.L.tables)
    if (t.ablation) ablation_pairs(s, t, ablation);
  s.out["probability_of_improvement"] = poi;
  s.out["iqm"] = iqm;
  s.out["ablation_probability_of_improvement"] = ablation;
}

// The rule for the paper's claims, fixed before the runs: "A > B" is supported when A's 95%
// interval lies wholly above B's, contradicted when wholly below, inconclusive otherwise; "A >= B"
// (the paper: "perform equally well") is contradicted only when A's lies wholly below B's.
std::string verdict(std::pair<double, double> a, std::pair<double, double> b, bool or_equal) {
  if (std::isnan(a.first) || std::isnan(b.first)) return "not run";
  if (a.second < b.first) return "**contradicted**";
  if (or_equal) return "supported (not contradicted)";
  if (a.first > b.second) return "**supported**";
  return "inconclusive";
}

std::string too_few_seeds(std::size_t na, std::size_t nb) {
  return "too few seeds (n=" + std::to_string(na) + " vs " + std::to_string(nb) + ")";
}

// verdict() over seeds' intervals, or "too few seeds" when a side has fewer than the minimum.
std::string seeds_verdict(std::pair<double, double> a, std::pair<double, double> b, bool or_equal,
                          std::size_t na, std::size_t nb) {
  std::string v = verdict(a, b, or_equal);
  if (v != "not run" && std::min(na, nb) < kMinSeedsForAVerdict) v = too_few_seeds(na, nb);
  return v;
}

// A claim that a number lies in a band (the paper's "four to five seconds longer", "in about the
// expert's time"): supported when its interval lies wholly inside, contradicted when wholly
// outside, inconclusive when it straddles an end.
std::string band_verdict(std::pair<double, double> ci, double low, double high) {
  if (std::isnan(ci.first)) return "not run";
  if (ci.first >= low && ci.second <= high) return "**supported**";
  if (ci.second < low || ci.first > high) return "**contradicted**";
  return "inconclusive";
}

std::string above_zero(std::pair<double, double> ci) {
  if (std::isnan(ci.first)) return "not run";
  return ci.first > 0 ? "**supported**" : ci.second < 0 ? "**contradicted**" : "inconclusive";
}

const std::pair<double, double> kNotRun = {std::nan(""), std::nan("")};

// What the claims share: the numbers each reads, and the claims so far.
struct Claims {
  explicit Claims(SiteData& site) : s(site) {}
  SiteData& s;
  json list = json::array();

  json cell(const std::string& row, const std::string& task) const { return s.main_numbers(row, task); }
  static std::pair<double, double> seeds_ci(const json& c) {
    if (c.is_null() || !c.contains("seeds_ci95")) return kNotRun;
    return {c["seeds_ci95"][0].get<double>(), c["seeds_ci95"][1].get<double>()};
  }
  static std::pair<double, double> protocol_ci(const json& c) {
    if (c.is_null() || !c.contains("protocol")) return kNotRun;
    return {c["protocol"]["wilson95"][0].get<double>(), c["protocol"]["wilson95"][1].get<double>()};
  }
  static std::size_t seeds_of(const json& c) {
    return c.is_null() ? std::size_t{0} : c.value("success_per_seed", json::array()).size();
  }
  // BC's runs are test draws of one policy: the rule judges it by the paper protocol alone.
  static std::string unless_draws(std::string v, const std::vector<std::pair<json, std::string>>& sides) {
    for (const auto& [c, m] : sides)
      if (v != "not run" && draws_of_one_policy(c))
        v = "– (" + m + ": " + std::to_string(c["success_per_seed"].size()) + " test draw" +
            (c["success_per_seed"].size() == 1 ? "" : "s") + " of one policy; judged by the paper protocol)";
    return v;
  }
  // Durations. Over seeds: a bootstrap over the seeds' mean durations; by the paper protocol: a
  // bootstrap over its policy's successful test episodes (the paper's Table 3 is that).
  std::vector<const RunInfo*> runs(const std::string& row, const std::string& task) const {
    return s.runs_of(s.L.main_table, row, task);
  }
  std::vector<double> seed_durations(const std::string& row, const std::string& task) const {
    std::vector<double> v;
    for (const RunInfo* r : runs(row, task))
      if (!r->durations.empty()) v.push_back(mean_of(r->durations));
    return v;
  }
  std::vector<double> protocol_durations(const std::string& row, const std::string& task) const {
    const RunInfo* best = protocol_run(runs(row, task));
    return best ? best->durations : std::vector<double>{};
  }
  std::pair<double, double> ci_of(const std::vector<double>& v) const {
    return v.empty() ? kNotRun : stratified_bootstrap_ci({v}, s.options.resamples);
  }
  void add(json claim) { list.push_back(std::move(claim)); }
};

json claim(const char* kind, const std::string& id, const std::string& task, const std::string& v1,
           const std::string& v2) {
  json c = {{"kind", kind}, {"claim", id}, {"task", task}, {"verdict_seeds", v1}};
  if (!v2.empty()) c["verdict_protocol"] = v2;
  return c;
}

// The paper's success claims per task, in its words (the layout's claims.success).
void success_claims(Claims& ct) {
  for (const auto& task : ct.s.L.tasks)
    for (const auto& c : ct.s.L.success_claims) {
      if (!c.tasks.empty() && std::find(c.tasks.begin(), c.tasks.end(), task.key) == c.tasks.end()) continue;
      const json ca = ct.cell(c.a, task.key), cb = ct.cell(c.b, task.key);
      const std::string v1 = ct.unless_draws(
          seeds_verdict(ct.seeds_ci(ca), ct.seeds_ci(cb), c.or_equal, ct.seeds_of(ca), ct.seeds_of(cb)),
          {{ca, c.a}, {cb, c.b}});
      json j = claim("success", c.a + (c.or_equal ? " >= " : " > ") + c.b, task.key, v1,
                     verdict(ct.protocol_ci(ca), ct.protocol_ci(cb), c.or_equal));
      j.update({{"a", c.a}, {"b", c.b}, {"or_equal", c.or_equal}});
      j.update({{"a_ci", ci_json(ct.seeds_ci(ca))}, {"b_ci", ci_json(ct.seeds_ci(cb))}});
      ct.add(j);
    }
}

// "A's successful episodes are longer than B's" (the layout's claims.longer).
void longer_claims(Claims& ct) {
  for (const auto& c : ct.s.L.longer_claims) {
    const json ca = ct.cell(c.a, c.a_task), cb = ct.cell(c.b, c.b_task);
    const auto sa = ct.seed_durations(c.a, c.a_task), sb = ct.seed_durations(c.b, c.b_task);
    const std::string v1 = ct.unless_draws(
        seeds_verdict(ct.ci_of(sa), ct.ci_of(sb), false, sa.size(), sb.size()), {{ca, c.a}, {cb, c.b}});
    const std::string v2 = verdict(ct.ci_of(ct.protocol_durations(c.a, c.a_task)),
                                   ct.ci_of(ct.protocol_durations(c.b, c.b_task)), false);
    json j = claim("longer", "duration " + c.a + " > " + c.b, c.a_task, v1, v2);
    j.update({{"against_task", c.b_task}, {"a", c.a}, {"b", c.b}});
    j.update({{"a_ci", ci_json(ct.ci_of(sa))}, {"b_ci", ci_json(ct.ci_of(sb))}});
    ct.add(j);
  }
}

// "Four to five seconds longer": the difference of two columns' mean durations in a band.
void longer_by_claims(Claims& ct) {
  auto minus = [](double x, double y) { return x - y; };
  const std::string durations = ct.s.L.main().durations_key;
  for (const auto& c : ct.s.L.longer_by_claims)
    for (const auto& m : c.methods) {
      const json ca = ct.cell(m, c.task), cb = ct.cell(m, c.against);
      const auto sa = ct.seed_durations(m, c.task), sb = ct.seed_durations(m, c.against);
      const auto d1 = two_sample_ci(sa, sb, minus, ct.s.options.resamples);
      const auto d2 = two_sample_ci(ct.protocol_durations(m, c.task), ct.protocol_durations(m, c.against),
                                    minus, ct.s.options.resamples);
      std::string v1 = band_verdict(d1, c.low_s, c.high_s);
      if (v1 != "not run" && std::min(sa.size(), sb.size()) < kMinSeedsForAVerdict)
        v1 = too_few_seeds(sa.size(), sb.size());
      v1 = ct.unless_draws(v1, {{ca, m}, {cb, m}});
      const json pa = paper_cell(ct.s.paper, durations, m, c.task),
                 pb = paper_cell(ct.s.paper, durations, m, c.against);
      json j = claim("longer_by",
                     "duration " + m + " (" + c.task + ") - (" + c.against + ") in [" +
                         format_number(c.low_s) + ", " + format_number(c.high_s) + "] s",
                     c.task, v1, band_verdict(d2, c.low_s, c.high_s));
      j.update({{"against_task", c.against}, {"a", m}, {"low_s", c.low_s}, {"high_s", c.high_s}});
      j.update({{"a_ci", ci_json(d1)}, {"a_protocol_ci", ci_json(d2)}});
      j["paper"] =
          pa.is_array() && pb.is_array() ? json(pa[0].get<double>() - pb[0].get<double>()) : json(nullptr);
      ct.add(j);
    }
}

// "Our method can learn from a human expert": ours' successful episodes within a tolerance of
// the demonstrations' mean time (the ratio of the means, both resampled).
void expert_time_claims(Claims& ct) {
  auto ratio = [](double x, double y) { return x / y; };
  const double tol = ct.s.L.expert_time_tolerance;
  for (const auto& task : ct.s.L.tasks)
    for (const auto& m : ct.s.L.expert_time_methods) {
      auto found = ct.s.demo_durations.find(task.key);
      const std::vector<double> demos =
          found == ct.s.demo_durations.end() ? std::vector<double>{} : found->second;
      const auto sa = ct.seed_durations(m, task.key);
      const auto r1 = two_sample_ci(sa, demos, ratio, ct.s.options.resamples);
      const auto r2 = two_sample_ci(ct.protocol_durations(m, task.key), demos, ratio, ct.s.options.resamples);
      std::string v1 = band_verdict(r1, 1 - tol, 1 + tol);
      if (v1 != "not run" && sa.size() < kMinSeedsForAVerdict)
        v1 = "too few seeds (n=" + std::to_string(sa.size()) + ")";
      json j =
          claim("expert_time", "duration " + m + " within " + fmt(100 * tol, 0) + "% of the demonstrations'",
                task.key, v1, band_verdict(r2, 1 - tol, 1 + tol));
      j.update({{"a", m}, {"tolerance", tol}, {"a_ci", ci_json(r1)}, {"a_protocol_ci", ci_json(r2)}});
      j["demonstrations_mean_s"] = demos.empty() ? json(nullptr) : json(mean_of(demos));
      ct.add(j);
    }
}

// "The behavior of SAC is much more aggressive ... more collisions happen in the intersection":
// the share of test episodes that end in a collision, the baseline's above ours'.
void collision_claims(Claims& ct) {
  auto per_seed = [](const std::vector<const RunInfo*>& runs) {
    std::vector<double> v;
    for (const RunInfo* r : runs)
      if (r->evaluated && r->episodes > 0) v.push_back(100.0 * r->collisions / r->episodes);
    return v;
  };
  auto protocol = [](const std::vector<const RunInfo*>& runs) {
    const RunInfo* best = protocol_run(runs);
    if (!best) return kNotRun;
    auto w = wilson_interval(best->collisions, best->episodes);
    return std::pair<double, double>{100 * w.first, 100 * w.second};
  };
  const std::string& base = ct.s.L.collision_baseline;
  for (const auto& task : ct.s.L.collision_tasks)
    for (const auto& m : ct.s.L.collision_methods) {
      const auto base_runs = ct.runs(base, task), our_runs = ct.runs(m, task);
      const auto sa = per_seed(base_runs), sb = per_seed(our_runs);
      json j = claim("collisions", "collisions " + base + " > " + m, task,
                     seeds_verdict(ct.ci_of(sa), ct.ci_of(sb), false, sa.size(), sb.size()),
                     verdict(protocol(base_runs), protocol(our_runs), false));
      j.update({{"a", base}, {"b", m}, {"a_ci", ci_json(ct.ci_of(sa))}, {"b_ci", ci_json(ct.ci_of(sb))}});
      ct.add(j);
    }
}

// Tables 4 and 5 (Section V.D): "using the ensemble expert policy with both policy and model
// uncertainty estimations, as well as increasing training examples, can lead to better
// performance, especially for more difficult tasks". Each row of an ablation table at least the
// one before it, per task.
void ablation_order_claims(Claims& ct, const SiteLayout::Table& t) {
  for (const auto& task : ct.s.L.tasks)
    for (std::size_t i = t.rows.size() - 1; i >= 1; --i) {
      const std::string a = t.rows[i].key, b = t.rows[i - 1].key;
      const json ca = ct.s.numbers_of(t.key, a, task.key), cb = ct.s.numbers_of(t.key, b, task.key);
      json j = claim("ablation_order", t.short_name + " " + a + " >= " + b, task.key,
                     seeds_verdict(ct.seeds_ci(ca), ct.seeds_ci(cb), true, ct.seeds_of(ca), ct.seeds_of(cb)),
                     verdict(ct.protocol_ci(ca), ct.protocol_ci(cb), true));
      j.update({{"table", t.key}, {"table_short", t.short_name}, {"a", a}, {"b", b}});
      j.update({{"a_label", a + t.row_label_suffix}, {"b_label", b + t.row_label_suffix}});
      j.update({{"a_ci", ci_json(ct.seeds_ci(ca))}, {"b_ci", ci_json(ct.seeds_ci(cb))}});
      ct.add(j);
    }
}

// "Especially for more difficult tasks": the gap between an ablation table's ends wider in the
// hard task than in the easy one. The difference of the two tasks' differences, its interval
// from resampling the four cells' seeds (or, for the paper protocol, their policies' test
// episodes) apart, supported when wholly above 0.
void ablation_gap_claim(Claims& ct, const SiteLayout::Table& t) {
  const std::string top = t.rows.back().key, bottom = t.rows.front().key;
  const std::string &hard = ct.s.L.ablation_hard, &easy = ct.s.L.ablation_easy;
  const json cells[] = {ct.s.numbers_of(t.key, top, hard), ct.s.numbers_of(t.key, bottom, hard),
                        ct.s.numbers_of(t.key, top, easy), ct.s.numbers_of(t.key, bottom, easy)};
  std::vector<std::vector<double>> seeds, episodes;
  std::size_t fewest = SIZE_MAX;
  for (const json& c : cells) {
    std::vector<double> per_seed, per_episode;
    if (!c.is_null()) {
      for (const auto& x : c.value("success_per_seed", json::array())) per_seed.push_back(x.get<double>());
      if (c.contains("protocol")) {
        const int k = c["protocol"]["successes"], n = c["protocol"]["episodes"];
        per_episode.assign(static_cast<std::size_t>(n), 0.0);
        std::fill(per_episode.begin(), per_episode.begin() + k, 100.0);
      }
    }
    fewest = std::min(fewest, per_seed.size());
    seeds.push_back(per_seed);
    episodes.push_back(per_episode);
  }
  auto gap_growth = [](const std::vector<double>& m) { return (m[0] - m[1]) - (m[2] - m[3]); };
  const auto d1 = resampled_means_ci(seeds, gap_growth, ct.s.options.resamples);
  const auto d2 = resampled_means_ci(episodes, gap_growth, ct.s.options.resamples);
  std::string v1 = above_zero(d1);
  if (v1 != "not run" && fewest < kMinSeedsForAVerdict)
    v1 = "too few seeds (n=" + std::to_string(fewest) + " in a cell)";
  json j = claim("ablation_gap", t.short_name + " " + top + " - " + bottom + " grows with difficulty", hard,
                 v1, above_zero(d2));
  j.update({{"against_task", easy}, {"table", t.key}, {"table_short", t.short_name}});
  j.update({{"a_label", top + t.row_label_suffix}, {"b_label", bottom + t.row_label_suffix}});
  j.update({{"a_ci", ci_json(d1)}, {"a_protocol_ci", ci_json(d2)}});
  const json p[] = {paper_cell(ct.s.paper, t.key, top, hard), paper_cell(ct.s.paper, t.key, bottom, hard),
                    paper_cell(ct.s.paper, t.key, top, easy), paper_cell(ct.s.paper, t.key, bottom, easy)};
  j["paper"] =
      p[0].is_number() && p[1].is_number() && p[2].is_number() && p[3].is_number()
          ? json((p[0].get<double>() - p[1].get<double>()) - (p[2].get<double>() - p[3].get<double>()))
          : json(nullptr);
  ct.add(j);
}

// Either reading of the sample efficiency: supported when ours gets there in fewer steps in
// 97.5% of resamples (the interval's upper end below 1), contradicted when it does not get there
// at all in 97.5% of them (the lower end "not reached"); like every verdict over seeds, only with
// at least kMinSeedsForAVerdict on each side (one seed each resamples to an interval of width 0).
void efficiency_claims(Claims& ct) {
  for (const auto& e : ct.s.out["sample_efficiency"]) {
    const std::size_t n_base = e["seeds"]["sac"], n_ours = e["seeds"]["ours"];
    auto efficiency_verdict = [&](const json& ci) -> std::string {
      if (std::min(n_base, n_ours) < kMinSeedsForAVerdict) return too_few_seeds(n_ours, n_base);
      if (ci[1].is_number() && ci[1].get<double>() < 1.0) return "**supported**";
      return ci[0].is_null() ? "**contradicted**" : "inconclusive";
    };
    const std::string ours = e["ours"];
    json j = claim("efficiency", ours + " sample efficiency", e["task"], efficiency_verdict(e["ci95"]), "");
    j.update({{"a", ours}, {"b", e["baseline"]}, {"fraction", e["fraction"]}});
    ct.add(j);
    // Reading (2): against the step at which the baseline itself first reaches its final success.
    j = claim("efficiency_of_baseline", ours + " sample efficiency (reading 2)", e["task"],
              efficiency_verdict(e["of_sac_step_ci95"]), "");
    j.update({{"a", ours}, {"b", e["baseline"]}, {"fraction", e["of_sac_step"]}});
    ct.add(j);
  }
}

void compute_claims(SiteData& s) {
  Claims ct(s);
  success_claims(ct);
  longer_claims(ct);
  longer_by_claims(ct);
  expert_time_claims(ct);
  collision_claims(ct);
  for (const auto& t : s.L.tables) {
    if (!t.ablation) continue;
    ablation_order_claims(ct, t);
    if (!s.L.ablation_hard.empty()) ablation_gap_claim(ct, t);
  }
  efficiency_claims(ct);
  s.out["claims"] = ct.list;
}

// Training diagnostics of the main table's runs: KL to the prior and the multiplier/temperature.
void compute_diagnostics(SiteData& s) {
  std::vector<CurvePanel> kl, multiplier;
  for (const auto& task : s.L.tasks) {
    CurvePanel k{task.title + ": KL(agent || prior)", "KL (batch mean)", false, true, {}, 0};
    CurvePanel m{task.title + ": lambda / temperature", "lambda (PC), temperature (SAC)", false, true, {}, 0};
    for (const auto& row : s.L.main().rows)
      for (const RunInfo* r : s.runs_of(s.L.main_table, row.key, task.key)) {
        auto kv = updates_column(r->record->dir, "kl");
        if (!kv.empty()) k.by_method[row.key].push_back(kv);
        auto mv = multiplier_points(r->record->dir);
        if (!mv.empty()) m.by_method[row.key].push_back(mv);
      }
    kl.push_back(k);
    multiplier.push_back(m);
  }
  json out = json::array();
  for (auto& [name, panels, caption] :
       std::vector<std::tuple<std::string, std::vector<CurvePanel>, std::string>>{
           {"diagnostics_kl", kl,
            "KL divergence of the agent's policy from the expert prior on its training batches"},
           {"diagnostics_multiplier", multiplier,
            "the policy constraint's Lagrange multiplier lambda and SAC's entropy temperature"}}) {
    json d = {{"name", name}, {"caption", caption}, {"figure", nullptr}};
    if (!write_curve_panels(s.figure(name), panels, s.options.smooth_steps, s.L.colours).empty()) {
      d["figure"] = "figures/" + name + ".png";
      s.add_figure(d["figure"]);
    }
    out.push_back(d);
  }
  s.out["diagnostics"] = out;
}

// Each training run's time and steps per second (updates.csv), per machine class and machine.
void speed_of_runs(SiteData& s, json& speed) {
  struct Row {
    std::string method, task, machine, machine_class;
    int seed, threads;
    TrainingTime time;
  };
  std::vector<Row> rows;
  for (const RunInfo* info : s.distinct_runs) {
    if (info->training.seconds <= 0) continue;  // BC and runs without updates.csv rows train no steps here
    const json stages =
        info->provenance.is_object() ? info->provenance.value("stages", json::object()) : json::object();
    rows.push_back({info->record->method, info->record->task, machine_of(info->provenance),
                    machine_class_of(info->provenance), info->record->seed,
                    stage_threads(stages.value("train", json::object())), info->training});
  }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return std::tie(a.task, a.method, a.seed) < std::tie(b.task, b.method, b.seed);
  });
  // By machine class (the CPU's vector extensions and the kernels that ran: docs/portability.md),
  // then by machine within it: the model name alone does not tell an AVX-512 machine from another.
  std::map<std::string, std::map<std::string, std::pair<int, TrainingTime>>> classes;
  for (const auto& r : rows) {
    speed["runs"].push_back(
        {{"method", r.method},
         {"task", r.task},
         {"seed", r.seed},
         {"machine", r.machine},
         {"machine_class", r.machine_class},
         {"threads", r.threads},
         {"training_s", r.time.seconds},
         {"steps", r.time.steps},
         {"steps_per_s", r.time.steps / r.time.seconds},
         {"update_share",
          r.time.split_seconds > 0 ? json(r.time.update_seconds / r.time.split_seconds) : json(nullptr)}});
    auto& m = classes[r.machine_class][r.machine];
    ++m.first;
    m.second.steps += r.time.steps;
    m.second.seconds += r.time.seconds;
  }
  for (const auto& [machine_class, machines] : classes)
    for (const auto& [name, m] : machines)
      speed["machines"].push_back({{"machine_class", machine_class},
                                   {"machine", name},
                                   {"runs", m.first},
                                   {"training_s", m.second.seconds},
                                   {"steps_per_s", m.second.steps / m.second.seconds}});
}

// "Speed of these runs": the runs' training speed, the prior fits from the ledger's stage
// records, and the sweep's calendar span.
void compute_speed(SiteData& s) {
  json speed = {{"runs", json::array()}, {"machines", json::array()}, {"priors", json::array()}};
  speed_of_runs(s, speed);
  long first = -1, last = -1;
  for (const RunInfo* info : s.distinct_runs)
    if (info->provenance.is_object()) widen_span(info->provenance, first, last);
  for (const json& record : s.stage_records) {
    const json provenance = record.value("provenance", json::object());
    widen_span(provenance, first, last);
    if (record.value("kind", std::string()) != "prior") continue;
    const json st = provenance.value("stages", json::object()).value("prior", json::object());
    const json result = st.value("result", json::object());
    const json prior = record.value("config", json::object()).value("prior", json::object());
    // The fit's time per unit of work in the units its report gives (member_epochs); a record
    // made before priors reported them (2026-12-23) has the ensemble's members and epochs in its
    // prior block, which is what its fit ran.
    const double units = result.contains("member_epochs") ? json_number(result["member_epochs"])
                                                          : std::max(1, prior.value("members", 1)) *
                                                                static_cast<double>(prior.value("epochs", 0));
    speed["priors"].push_back(
        {{"key", record.value("key", std::string())},
         {"name", prior.value("name", std::string())},
         {"member_epochs", units},
         {"frames", json_number(result.value("train_frames", json()))},
         {"fit_s", json_number(result.value("fit_seconds", json()))},
         {"s_per_epoch_and_member", json_number(result.value("fit_seconds", json())) / units},
         {"threads", stage_threads(st)},
         {"machine", machine_of(provenance)}});
  }
  speed["first_stage_start"] = site::utc_text(first);
  speed["last_stage_end"] = site::utc_text(last);
  speed["span_hours"] = first >= 0 && last >= first ? json((last - first) / 3600.0) : json(nullptr);
  s.out["speed"] = speed;
}

}  // namespace

json compute_results_site(const std::vector<RunRecord>& records, const SiteLayout& layout, const json& paper,
                          const SiteOptions& options) {
  fs::create_directories(fs::path(options.dir) / "figures");
  SiteData s(layout, paper, options);
  s.infos.reserve(records.size());
  for (const auto& r : records) s.infos.push_back(info_of(r));
  for (const auto& info : s.infos)
    s.cells[{table_of(*info.record, layout), info.record->paper_row, info.record->paper_task}].push_back(
        &info);
  // A row that is the main table's runs (Table 4's policy+model, Table 5's 40 demonstrations: the
  // value penalty with the paper's prior) holds them beside any of its own.
  for (const auto& t : layout.tables)
    for (const auto& row : t.rows) {
      if (row.runs_of_row.empty() || t.key == layout.main_table) continue;
      for (const auto& task : layout.tasks) {
        auto main = s.cells.find({layout.main_table, row.runs_of_row, task.key});
        if (main == s.cells.end()) continue;
        // A run of the row's own under the same train key is that very run: once.
        auto& cell = s.cells[{t.key, row.key, task.key}];
        std::set<std::string> held;
        for (const RunInfo* r : cell) held.insert(train_key_of(*r));
        for (const RunInfo* r : main->second)
          if (held.insert(train_key_of(*r)).second) cell.push_back(r);
      }
    }
  for (const auto& [key, runs] : s.cells)
    if (const SiteLayout::Table* t = layout.table(std::get<0>(key)))
      s.numbers[key] = cell_json(runs, paper, *t, std::get<1>(key), std::get<2>(key));
  s.stage_records = read_stage_records(options.stage_record_dirs);
  s.demo_durations = demonstration_durations(s.stage_records, s.infos);
  s.out["command"] = options.command;
  s.out["smooth_steps"] = options.smooth_steps;
  s.out["min_seeds_for_a_verdict"] = kMinSeedsForAVerdict;
  compute_header(s);
  compute_tables(s);
  compute_prior_probes(s);
  compute_dynamics(s);
  compute_sample_efficiency(s);
  compute_aggregates(s);
  compute_claims(s);
  compute_diagnostics(s);
  compute_speed(s);
  json notes = json::array();
  for (const auto& file : options.notes_files) {
    std::error_code ec;
    if (fs::exists(file, ec)) notes.push_back({{"file", file}, {"text", read_text_file(file)}});
  }
  s.out["notes"] = notes;
  s.out["appendix"] = options.appendix;
  s.out["paper"] = paper;
  return s.out;
}

}  // namespace priorlab
