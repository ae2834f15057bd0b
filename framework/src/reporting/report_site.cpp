// The results site: docs/results/README.md and its figures, every table and figure of the paper
// from a ledger (or run folders), with the paper's numbers beside ours. Each cell reports the
// paper's protocol (the best-return policy of the run with the best training score, its test
// episodes, a Wilson interval) and the robust one (every seed's policy, a bootstrap interval
// over seeds).
#include "reporting/report_site.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "records/records.h"
#include "reporting/plots.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {

const std::vector<std::pair<std::string, std::string>> kTasks = {{"left_turn_aggressive", "Left turn (A)"},
                                                                 {"left_turn_conservative", "Left turn (C)"},
                                                                 {"roundabout", "Roundabout"}};

const std::vector<std::string> kLeftTurns = {"left_turn_aggressive", "left_turn_conservative"};

// A task's column title ("Left turn (A)"), or the task itself when it is not one of the paper's.
std::string task_name(const std::string& task) {
  for (const auto& t : kTasks)
    if (t.first == task) return t.second;
  return task;
}

struct TableSpec {
  std::string key, title, figure;
  std::vector<std::pair<std::string, std::string>> rows;  // paper_row, printed name
};
const std::vector<TableSpec>& table_specs() {
  static const std::vector<TableSpec> specs = {
      {"table2_success_rate_percent",
       "Table 2: testing success rate (%)",
       "Fig. 4",
       {{"bc", "BC"},
        {"gail", "GAIL"},
        {"ppo", "PPO"},
        {"sac", "SAC"},
        {"policy_constraint", "Ours (policy constraint)"},
        {"value_penalty", "Ours (value penalty)"}}},
      {"table4_prior_uncertainty_success_percent",
       "Table 4: testing success rate (%) by the prior's uncertainty",
       "Fig. 6",
       {{"fixed_sigma", "Fixed uncertainty"},
        {"gaussian", "Policy uncertainty"},
        {"ensemble", "Policy+model uncertainty"}}},
      {"table5_demo_count_success_percent",
       "Table 5: testing success rate (%) by the number of demonstrations",
       "Fig. 7",
       {{"10", "Sample size = 10"}, {"20", "Sample size = 20"}, {"40", "Sample size = 40"}}}};
  return specs;
}

std::string fmt(double v, int decimals) {
  if (std::isnan(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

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
struct TrainingTime {
  double steps = 0, seconds = 0;
};

TrainingTime training_time(const std::string& run_dir) {
  TrainingTime t;
  for (const auto& [step, wall] : updates_column(run_dir, "wall_s")) {
    t.steps = step;
    t.seconds += wall;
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
  long best_step = -1;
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

RunInfo info_of(const RunRecord& r) {
  RunInfo info;
  info.record = &r;
  std::error_code ec;
  for (const fs::path& f : {fs::path(r.dir) / "best.json", fs::path(r.dir) / "best" / "best.json"})
    if (fs::exists(f, ec)) {
      json best = read_json_file(f.string());
      info.train_score = json_number(best.value("score", json()));
      info.best_step = best.value("step", -1L);
      break;
    }
  if (std::isnan(info.train_score)) {
    auto points = metrics_points(r.dir, false);
    if (!points.empty()) {
      double sum = 0;
      std::size_t n = std::min<std::size_t>(20, points.size());
      for (std::size_t i = points.size() - n; i < points.size(); ++i) sum += points[i].second;
      info.train_score = sum / static_cast<double>(n);
    }
  }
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

struct Cell {
  std::vector<const RunInfo*> runs;
};
using Cells = std::map<std::tuple<std::string, std::string, std::string>, Cell>;  // table, row, task

json cell_json(const Cell& cell, const json& paper, const std::string& table, const std::string& row,
               const std::string& task) {
  json out = {{"table", table}, {"row", row}, {"task", task}, {"runs", cell.runs.size()}};
  std::vector<double> per_seed, durations;
  std::vector<int> seeds;
  // Runs that share a train key are test draws of one policy (BC: the prior's mean, whatever
  // the seed), not seeds of a method: the page counts both.
  std::set<std::string> train_keys;
  bool stepless = !cell.runs.empty();  // every run fitted without environment steps (BC)
  for (const RunInfo* r : cell.runs) {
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
  if (const RunInfo* best = protocol_run(cell.runs)) {
    auto w = wilson_interval(best->successes, best->episodes);
    out["protocol"] = {
        {"seed", best->record->seed},
        {"run", fs::path(best->record->dir).filename().string()},
        {"train_score", std::isnan(best->train_score) ? json(nullptr) : json(best->train_score)},
        {"policy", best->record->eval.value("policy", std::string("final"))},
        {"policy_step", best->record->eval.value("policy_step", 0L)},
        {"successes", best->successes},
        {"episodes", best->episodes},
        {"success", 100.0 * best->successes / std::max(1, best->episodes)},
        {"wilson95", {100.0 * w.first, 100.0 * w.second}},
        {"duration_mean_s", best->durations.empty() ? json(nullptr) : json(mean_of(best->durations))},
        {"duration_sd_s", best->durations.size() < 2 ? json(nullptr) : json(sample_sd(best->durations))}};
  }
  out["paper"] = paper_cell(paper, table, row, task);
  if (table == "table2_success_rate_percent")
    out["paper_duration_s"] = paper_cell(paper, "table3_duration_seconds_mean_sd", row, task);
  return out;
}

std::string success_cell(const json& c) {
  std::string s;
  if (c.contains("protocol")) {
    const json& p = c["protocol"];
    s += fmt(p["success"].get<double>(), 0) + " [" + fmt(p["wilson95"][0].get<double>(), 0) + ", " +
         fmt(p["wilson95"][1].get<double>(), 0) + "]";
  } else {
    s += "–";
  }
  s += " · ";
  if (!c["seeds_mean"].is_null())
    s += fmt(c["seeds_mean"].get<double>(), 1) + " [" + fmt(c["seeds_ci95"][0].get<double>(), 1) + ", " +
         fmt(c["seeds_ci95"][1].get<double>(), 1) + "] n=" + std::to_string(c["success_per_seed"].size()) +
         (draws_of_one_policy(c)
              ? std::string(c["success_per_seed"].size() == 1 ? " test draw" : " test draws") + " of " +
                    std::to_string(c["policies"].get<std::size_t>()) + " policy" +
                    (c["policies"].get<std::size_t>() == 1 ? "" : "ies")
              : std::string());
  else
    s += "–";
  s += " · **" + (c["paper"].is_number() ? fmt(c["paper"].get<double>(), 0) : std::string("–")) + "**";
  return s;
}

std::string duration_cell(const json& c) {
  auto pm = [](const json& m, const json& sd) {
    if (m.is_null()) return std::string("–");
    return fmt(m.get<double>(), 2) + " ± " + (sd.is_null() ? std::string("–") : fmt(sd.get<double>(), 2));
  };
  std::string s =
      c.contains("protocol") ? pm(c["protocol"]["duration_mean_s"], c["protocol"]["duration_sd_s"]) : "–";
  s += " · " + pm(c["seeds_duration_mean_s"], c["seeds_duration_sd_s"]);
  const json pd = c.value("paper_duration_s", json(nullptr));
  s += " · **" + (pd.is_array() ? pm(pd[0], pd[1]) : std::string("–")) + "**";
  return s;
}

// Fig. 5: speed, acceleration and curvature of one successful test episode, three rows.
std::vector<std::string> write_dynamics_figure(const std::string& base, const std::string& title,
                                               const json& episode, double step_seconds) {
  const json& d = episode["dynamics"];
  std::ofstream data(base + ".dat");
  const std::size_t n = d["speed"].size();
  for (std::size_t i = 0; i < n; ++i)
    data << format_number(static_cast<double>(i + 1) * step_seconds) << " "
         << format_number(d["speed"][i].get<double>()) << " " << format_number(d["accel"][i].get<double>())
         << " " << format_number(d["curvature"][i].get<double>()) << "\n";
  data.close();
  std::ofstream gp(base + ".gp");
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
  gp.close();
  run_gnuplot(base + ".gp", base);
  return {base + ".png", base + ".svg"};
}

// "What the priors are": each prior's std (the mean over the action dimensions) along the episodes
// of each state set of a probe (tools/probe_priors), one panel per set, one line per prior, and
// each prior's mean std on the demonstrations' own states dashed beside it.
std::vector<std::string> write_prior_probe_figure(const std::string& base, const std::string& title,
                                                  const json& probe, double step_seconds) {
  static const std::vector<std::pair<std::string, std::string>> rules = {
      {"ensemble", "#1f77b4"}, {"gaussian", "#ff7f0e"}, {"fixed_sigma", "#2ca02c"}};
  const json sets = probe.value("state_sets", json::array());
  if (sets.empty()) return {};
  auto demo_level = [&](const std::string& rule) {
    const json dims = probe["rules"][rule]["demo_states"]["dims"];
    double sum = 0;
    for (const auto& d : dims) sum += d["std_mean"].get<double>();
    return dims.empty() ? 0.0 : sum / static_cast<double>(dims.size());
  };
  std::ofstream gp(base + ".gp");
  for (std::size_t k = 0; k < sets.size(); ++k) {
    std::ofstream data(base + "_" + std::to_string(k) + ".dat");
    const std::size_t n = sets[k]["rules"]["ensemble"]["along_episodes"].size();
    for (std::size_t i = 0; i < n; ++i) {
      data << format_number(static_cast<double>(i + 1) * step_seconds);
      for (const auto& [rule, colour] : rules)
        data << " " << format_number(sets[k]["rules"][rule]["along_episodes"][i].get<double>());
      data << " " << sets[k]["rules"]["ensemble"]["episodes_running"][i].get<int>() << "\n";
    }
  }
  for (const char* terminal : {"png", "svg"}) {
    gp << (std::string(terminal) == "png" ? "set terminal pngcairo" : "set terminal svg") << " size 760,"
       << 340 * sets.size() + 40 << " font 'sans,10'\nset output " << gp_path(base + "." + terminal)
       << "\nset multiplot layout " << sets.size() << ",1 title " << gp_quote(title)
       << "\nset grid\nset xlabel 'time into the episode (s)'\nset ylabel 'prior std (mean over actions)'\n"
       << "set key below horizontal\n";
    for (std::size_t k = 0; k < sets.size(); ++k) {
      gp << "set title "
         << gp_quote(sets[k].value("name", std::string()) + " (" +
                     sets[k].value("demonstrator", std::string()) + ", " +
                     std::to_string(sets[k]["episodes"].size()) + " test flows)")
         << "\nplot ";
      for (std::size_t r = 0; r < rules.size(); ++r) {
        const auto& [rule, colour] = rules[r];
        gp << (r ? ", " : "") << gp_path(base + "_" + std::to_string(k) + ".dat") << " using 1:" << r + 2
           << " with lines lw 2 lc rgb '" << colour << "' title " << gp_quote(rule) << ", "
           << format_number(demo_level(rule)) << " with lines dt 2 lw 1 lc rgb '" << colour << "' notitle";
      }
      gp << "\n";
    }
    gp << "unset multiplot\n";
  }
  gp.close();
  run_gnuplot(base + ".gp", base);
  return {base + ".png", base + ".svg"};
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

// A bootstrap over one seed is that seed's number: an interval of width zero that "separates"
// from anything. The seeds verdict needs at least this many seeds on each side (BC, one policy
// per task, is judged by the paper-protocol verdict alone).
constexpr std::size_t kMinSeedsForAVerdict = 2;

// verdict() over seeds' intervals, or "too few seeds" when a side has fewer than the minimum.
std::string seeds_verdict(std::pair<double, double> a, std::pair<double, double> b, bool or_equal,
                          std::size_t na, std::size_t nb) {
  std::string v = verdict(a, b, or_equal);
  if (v != "not run" && std::min(na, nb) < kMinSeedsForAVerdict)
    v = "too few seeds (n=" + std::to_string(na) + " vs " + std::to_string(nb) + ")";
  return v;
}

std::string interval(double lo, double hi, int decimals) {
  return "[" + fmt(lo, decimals) + ", " + (std::isinf(hi) ? std::string("not reached") : fmt(hi, decimals)) +
         "]";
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

// A claim that a number lies in a band (the paper's "four to five seconds longer", "in about the
// expert's time"): supported when its interval lies wholly inside, contradicted when wholly
// outside, inconclusive when it straddles an end.
std::string band_verdict(std::pair<double, double> ci, double low, double high) {
  if (std::isnan(ci.first)) return "not run";
  if (ci.first >= low && ci.second <= high) return "**supported**";
  if (ci.second < low || ci.first > high) return "**contradicted**";
  return "inconclusive";
}

}  // namespace

std::string results_site_appendix() {
  return R"(## How this page is made

Runs live outside the checkout (a reproduction's folders hold checkpoints, replay and
demonstrations: hundreds of MB per run) and resume from their checkpoints; what they measured is
kept in git, in the results ledger `results/paper/` (docs/run_folder.md, "The results ledger"):

```
# from a fixed commit's build (a worktree outside the checkout), in the background:
nice priorlab run experiments/paper/main_roundabout.json --out /work/runs/paper   # one one-thread job per core
# as runs finish (any build): record them, commit the ledger
priorlab ledger add /work/runs/paper results/paper && git add results/paper
# regenerate this page
priorlab report results/paper --site docs/results
```

`plan` and `run` treat a run recorded in the ledger as done (the paper manifests name it), so a
new machine starts from the repository alone and runs only what is missing; the demonstrations
and priors it regenerates are checked against the SHA-256 the ledger recorded. The paper
manifests share one output folder and one ledger: SAC and PPO, which do not depend on the
demonstrator, are one run for both left turns and appear in both columns; BC is one policy per
task. What was found out about why a result differs from the paper's is written by hand in
`results/paper/notes.md`, which the page shows after the claims.
)";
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

// "Speed of these runs": each run's training time and steps per second from
// its updates.csv, the same per machine, the prior fits from the ledger's stage records, and the
// sweep's calendar span.
// `runs`: each run folder once; `stage_records`: read_stage_records'.
void write_speed_section(std::ostringstream& md, json& site, const std::vector<const RunInfo*>& runs,
                         const std::vector<json>& stage_records) {
  struct Row {
    std::string method, task, machine, machine_class;
    int seed, threads;
    TrainingTime time;
  };
  std::vector<Row> rows;
  long first = -1, last = -1;
  for (const RunInfo* info : runs) {
    if (info->provenance.is_object()) widen_span(info->provenance, first, last);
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
  md << "## Speed of these runs\n\n";
  json speed = {{"runs", json::array()}, {"machines", json::array()}, {"priors", json::array()}};
  if (rows.empty()) {
    md << "No run has training rows in updates.csv yet.\n\n";
  } else {
    md << "Training time and environment steps per second of each run, from its updates.csv (the sum of its "
          "rows' "
       << "wall_s: every segment of a resumed run, in wall time, with whatever else the machine ran "
          "meanwhile), and "
       << "the threads its train stage ran with:\n\n| method | task | seed | machine | threads | training "
          "(h) | "
       << "steps/s |\n|---|---|---|---|---|---|---|\n";
    // By machine class (the CPU's vector extensions and the kernels that ran: docs/portability.md),
    // then by machine within it: the model name alone does not tell an AVX-512 machine from another.
    std::map<std::string, std::map<std::string, std::pair<int, TrainingTime>>> classes;
    for (const auto& r : rows) {
      md << "| " << r.method << " | " << r.task << " | " << r.seed << " | " << r.machine << " | " << r.threads
         << " | " << fmt(r.time.seconds / 3600.0, 2) << " | " << fmt(r.time.steps / r.time.seconds, 1)
         << " |\n";
      speed["runs"].push_back({{"method", r.method},
                               {"task", r.task},
                               {"seed", r.seed},
                               {"machine", r.machine},
                               {"machine_class", r.machine_class},
                               {"threads", r.threads},
                               {"training_s", r.time.seconds},
                               {"steps", r.time.steps},
                               {"steps_per_s", r.time.steps / r.time.seconds}});
      auto& m = classes[r.machine_class][r.machine];
      ++m.first;
      m.second.steps += r.time.steps;
      m.second.seconds += r.time.seconds;
    }
    md << "\nPer machine class and machine (all their runs' steps over all their training hours; the class "
          "is the "
       << "CPU's vector extensions and the kernels the train stage ran, recorded since 2026-12-21):\n\n"
       << "| machine class | machine | runs | training (h) | steps/s |\n|---|---|---|---|---|\n";
    for (const auto& [machine_class, machines] : classes) {
      for (const auto& [name, m] : machines) {
        md << "| " << machine_class << " | " << name << " | " << m.first << " | "
           << fmt(m.second.seconds / 3600.0, 2) << " | " << fmt(m.second.steps / m.second.seconds, 1)
           << " |\n";
        speed["machines"].push_back({{"machine_class", machine_class},
                                     {"machine", name},
                                     {"runs", m.first},
                                     {"training_s", m.second.seconds},
                                     {"steps_per_s", m.second.steps / m.second.seconds}});
      }
    }
    md << "\n";
  }
  std::vector<json> priors;
  for (const json& record : stage_records) {
    const json provenance = record.value("provenance", json::object());
    widen_span(provenance, first, last);
    if (record.value("kind", std::string()) != "prior") continue;
    const json st = provenance.value("stages", json::object()).value("prior", json::object());
    const json result = st.value("result", json::object());
    const json prior = record.value("config", json::object()).value("prior", json::object());
    const int members = std::max(1, prior.value("members", 1));
    priors.push_back({{"key", record.value("key", std::string())},
                      {"name", prior.value("name", std::string())},
                      {"members", members},
                      {"epochs", prior.value("epochs", 0)},
                      {"frames", json_number(result.value("train_frames", json()))},
                      {"fit_s", json_number(result.value("fit_seconds", json()))},
                      {"s_per_epoch_and_member",
                       json_number(result.value("seconds_per_epoch", json())) / static_cast<double>(members)},
                      {"threads", stage_threads(st)},
                      {"machine", machine_of(provenance)}});
  }
  if (!priors.empty()) {
    md << "Prior fits (the ledger's prior stages; their own `fit_seconds` and `seconds_per_epoch`):\n\n| "
          "prior | "
       << "members | epochs | frames | fit (min) | s per epoch and member | threads | machine |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : priors) {
      md << "| " << p["name"].get<std::string>() << " " << p["key"].get<std::string>() << " | "
         << p["members"] << " | " << p["epochs"] << " | " << fmt(p["frames"].get<double>(), 0) << " | "
         << fmt(p["fit_s"].get<double>() / 60.0, 1) << " | "
         << fmt(p["s_per_epoch_and_member"].get<double>(), 2) << " | " << p["threads"] << " | "
         << p["machine"].get<std::string>() << " |\n";
      speed["priors"].push_back(p);
    }
    md << "\n";
  }
  md << "The whole sweep so far: the recorded stage starts and ends span " << utc_text(first) << " to "
     << utc_text(last) << " UTC, "
     << fmt(first >= 0 && last >= first ? (last - first) / 3600.0 : std::nan(""), 1)
     << " h of calendar time (a resumed stage records only its last start, so the sweep began earlier if its "
        "first "
     << "stage was resumed; the machine did other work meanwhile). Its CPU time is the CPU-hours at the top "
        "of this "
     << "page, where each run's training counts the hours above.\n\n";
  speed["first_stage_start"] = utc_text(first);
  speed["last_stage_end"] = utc_text(last);
  site["speed"] = speed;
}

namespace {

// What every section of the page reads: the runs and their cells (each cell's numbers computed
// once, a bootstrap each), the ledger's stage records, and the page being written.
struct Site {
  Site(const json& paper, const SiteOptions& options) : paper(paper), options(options) {}
  const json& paper;
  const SiteOptions& options;
  std::vector<RunInfo> infos;
  Cells cells;
  std::map<std::tuple<std::string, std::string, std::string>, json> cell_numbers;
  std::vector<json> stage_records;
  std::map<std::string, std::vector<double>> demo_durations;  // the expert's time per task
  std::set<long> budgets;                                     // training budgets (steps) of the runs
  std::vector<const RunInfo*> distinct_runs;                  // each run folder once
  std::ostringstream md;
  json site = {{"tables", json::object()}, {"figures", json::array()}};

  json numbers_of(const std::string& table, const std::string& row, const std::string& task) const {
    auto it = cell_numbers.find({table, row, task});
    return it == cell_numbers.end() ? json(nullptr) : it->second;
  }
};

// The separator-joined items of a container of strings.
template <typename Container>
std::string join(const Container& items, const char* separator = ", ") {
  std::string out;
  for (const auto& x : items) out += (out.empty() ? "" : separator) + std::string(x);
  return out;
}

// The page's first lines: what it holds (runs, budget, machines, commits, CPU-hours) and how to
// read a cell.
void write_header(Site& s) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const std::vector<RunInfo>& infos = s.infos;
  std::set<long>& budgets = s.budgets;
  std::vector<const RunInfo*>& distinct_runs = s.distinct_runs;
  const std::vector<json>& stage_records = s.stage_records;
  // Budget, seeds, machines, CPU-hours.
  std::set<std::string> hosts, commits, classes;
  bool stepless = false;  // BC: the prior's mean, no environment steps
  std::set<std::string> distinct_dirs;
  double cpu = 0;
  for (const auto& info : infos) {
    if (!distinct_dirs.insert(fs::weakly_canonical(info.record->dir).string()).second) continue;
    distinct_runs.push_back(&info);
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
  for (const json& record : stage_records) cpu += cpu_seconds(record.value("provenance", json::object()));
  std::set<std::string> budget_text;
  for (long b : budgets) budget_text.insert(std::to_string(b));
  md << "**" << distinct_dirs.size() << " runs** (" << infos.size()
     << " table entries: a run two manifests share is "
     << "counted in each); training budget " << join(budget_text) << " environment steps per run"
     << (stepless
             ? " (BC excepted: its policy is the prior's mean, fitted on the demonstrations, and takes none)"
             : "")
     << "; machines: " << join(hosts)
     << "; machine classes (CPU extensions, kernels): " << join(classes, " / ") << "; built from commit(s) "
     << join(commits) << "; **" << fmt(cpu / 3600.0, 1)
     << " CPU-hours** (stage wall time x threads, demonstrations and priors included).\n\n";
  site["runs"] = distinct_dirs.size();
  site["cpu_hours"] = cpu / 3600.0;

  md << "How to read a cell: **paper protocol** (the policy with the best training return of the run with "
        "the best "
        "training score, tested on the 50 test flows; its success rate with a Wilson 95% interval; when "
        "several "
        "seeds share the best training score, the lowest seed) · **robust** "
        "(every seed's best-return policy tested; the mean over seeds with a 95% bootstrap interval, n "
        "seeds; "
        "\"n test draws of 1 policy\" where the runs share one train key, as BC's do: the seed then only "
        "draws the "
        "test traffic) · "
        "**the paper's number** in bold. The paper tested one policy per method and task, so its number is "
        "comparable with the first figure; the second says how much that figure depends on the seed.\n\n";

  if (distinct_dirs.empty())
    md << "**No run is recorded in the ledger yet**: every cell below says \"not run\" beside the paper's "
          "number.\n\n";
}

// Table 3 beside Table 2: the durations, the demonstrations' own, and how the test episodes end.
void write_table3(Site& s, const TableSpec& spec) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const json& paper = s.paper;
  const Cells& cells = s.cells;
  const std::map<std::string, std::vector<double>>& demo_durations = s.demo_durations;
  auto numbers_of = [&](const std::string& table, const std::string& row, const std::string& task) {
    return s.numbers_of(table, row, task);
  };
  md << "## Table 3: duration of the successful test episodes (s)\n\n"
     << "Mean ± sd over the successful test episodes: of the paper-protocol policy · of every seed's policy "
        "· "
        "**the paper's**.\n\n| method |";
  for (const auto& t : kTasks) md << " " << t.second << " |";
  md << "\n|---|---|---|---|\n";
  for (const auto& [row, name] : spec.rows) {
    md << "| " << name << " |";
    for (const auto& [task, tname] : kTasks) {
      json c = numbers_of(spec.key, row, task);
      if (!c.is_null()) {
        md << " " << duration_cell(c) << " |";
        continue;
      }
      json pd = paper_cell(paper, "table3_duration_seconds_mean_sd", row, task);
      md << " not run · **"
         << (pd.is_array() ? fmt(pd[0].get<double>(), 2) + " ± " + fmt(pd[1].get<double>(), 2)
                           : std::string("–"))
         << "** |";
    }
    md << "\n";
  }
  md << "\n";
  // The expert the agents learn from, on the same clock (its train flows, the runs' test flows).
  std::vector<std::string> demo_parts;
  json demos_json = json::object();
  for (const auto& [task, tname] : kTasks) {
    auto it = demo_durations.find(task);
    if (it == demo_durations.end() || it->second.empty()) {
      demo_parts.push_back(tname + " not recorded");
      continue;
    }
    demo_parts.push_back(tname + " " + fmt(mean_of(it->second), 2) + " ± " + fmt(sample_sd(it->second), 2) +
                         " s (n=" + std::to_string(it->second.size()) + ")");
    demos_json[task] = {{"episodes", it->second.size()},
                        {"duration_mean_s", mean_of(it->second)},
                        {"duration_sd_s", sample_sd(it->second)}};
  }
  md << "The demonstrations (the demonstrator's kept episodes on the train flows; ours' \"expert's time\" "
        "claim "
        "below is judged against them): "
     << join(demo_parts, "; ") << ".\n\n";
  site["demonstration_durations"] = demos_json;

  // How the test episodes end: Table 3's claims about collisions read this.
  md << "### How the test episodes end\n\nEvery seed's test episodes (50 a policy) by outcome; the time into "
        "the episode of its collisions (median [quartiles]).\n\n| task | method | episodes | success | "
        "collision | timeout | off road | collision at (s) |\n|---|---|---:|---:|---:|---:|---:|---|\n";
  json outcome_rows = json::array();
  for (const auto& [task, tname] : kTasks)
    for (const auto& [row, name] : spec.rows) {
      auto it = cells.find({spec.key, row, task});
      if (it == cells.end()) continue;
      std::map<std::string, int> counts;
      std::vector<double> times;
      int episodes = 0;
      for (const RunInfo* r : it->second.runs) {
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
      md << "| " << tname << " | " << name << " | " << episodes << " | " << counts["success"] << " | "
         << counts["collision"] << " | " << counts["timeout"] << " | " << counts["off_road"] << " | "
         << (times.empty() ? std::string("–")
                           : fmt(at(0.5), 1) + " [" + fmt(at(0.25), 1) + ", " + fmt(at(0.75), 1) + "]")
         << " |\n";
      outcome_rows.push_back({{"task", task},
                              {"method", row},
                              {"episodes", episodes},
                              {"outcomes", counts},
                              {"collision_median_s", times.empty() ? json(nullptr) : json(at(0.5))}});
    }
  site["outcomes"] = outcome_rows;
  md << "\n";
}

void write_table_curves(Site& s, const TableSpec& spec) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const SiteOptions& options = s.options;
  const Cells& cells = s.cells;
  const std::set<long>& budgets = s.budgets;
  // The learning curves of this table: one panel per task.
  std::vector<CurvePanel> panels;
  double budget = budgets.empty() ? 0 : static_cast<double>(*budgets.rbegin());
  for (const auto& [task, tname] : kTasks) {
    CurvePanel panel{tname, "success rate (last 20 episodes)", true, false, {}, budget};
    for (const auto& [row, name] : spec.rows) {
      auto it = cells.find({spec.key, row, task});
      if (it == cells.end()) continue;
      for (const RunInfo* r : it->second.runs) {
        auto points = metrics_points(r->record->dir, true, rolling_window_of(r->record->config));
        if (!points.empty() && r->record->config.value("train", json::object()).value("steps", 0) > 1)
          panel.by_method[r->record->method].push_back(points);
      }
    }
    panels.push_back(panel);
  }
  std::string figure = spec.figure == "Fig. 4"   ? "fig4_learning_curves"
                       : spec.figure == "Fig. 6" ? "fig6_prior_uncertainty"
                                                 : "fig7_demo_count";
  auto files =
      write_curve_panels((fs::path(options.dir) / "figures" / figure).string(), panels, options.smooth_steps);
  if (!files.empty()) {
    md << "### " << spec.figure << ": learning curves\n\n![" << spec.figure << "](figures/" << figure
       << ".png)\n\n"
       << "Success over the last 20 training episodes, from the episode that fills the first window (before "
          "it "
       << "the rate is over fewer episodes: a lucky first episode reads as 100%), EMA over "
       << fmt(options.smooth_steps, 0)
       << " steps, mean over seeds with a 95% bootstrap band (runs resampled).\n\n";
    site["figures"].push_back("figures/" + figure + ".png");
  }
}

// Every table of the paper with the paper's numbers beside ours, Table 3 beside Table 2, and
// each table's learning curves.
void write_tables(Site& s) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const json& paper = s.paper;
  auto numbers_of = [&](const std::string& table, const std::string& row, const std::string& task) {
    return s.numbers_of(table, row, task);
  };
  // Every table of the paper, whether or not its runs exist yet: what is missing shows.
  for (const auto& spec : table_specs()) {
    md << "## " << spec.title << "\n\n| method |";
    for (const auto& t : kTasks) md << " " << t.second << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < kTasks.size(); ++i) md << "---|";
    md << "\n";
    json table = json::array();
    for (const auto& [row, name] : spec.rows) {
      md << "| " << name << " |";
      for (const auto& [task, tname] : kTasks) {
        json c = numbers_of(spec.key, row, task);
        if (c.is_null()) {
          json p = paper_cell(paper, spec.key, row, task);
          md << " not run · **" << (p.is_number() ? fmt(p.get<double>(), 0) : "–") << "** |";
          continue;
        }
        table.push_back(c);
        md << " " << success_cell(c) << " |";
      }
      md << "\n";
    }
    site["tables"][spec.key] = table;
    md << "\n";
    if (spec.key == "table2_success_rate_percent") write_table3(s, spec);
    write_table_curves(s, spec);
  }
}

void write_prior_probes(Site& s) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const SiteOptions& options = s.options;
  const std::vector<RunInfo>& infos = s.infos;
  // What the priors are: the probes the ledger keeps (LEDGER/priors/TASK.json,
  // written by tools/probe_priors).
  md << "## What the priors are: their uncertainty on and off the demonstrations\n\n";
  json probes_json = json::array();
  std::vector<json> probes;
  for (const auto& file : options.probe_files) probes.push_back(read_json_file(file));
  if (probes.empty()) {
    md << "No probe is recorded yet (`tools/probe_priors`, docs/priors.md).\n\n";
  } else {
    md << "Each task's ensemble (the paper's, fitted on all 40 demonstrations) and the two priors of Table 4 "
          "it contains "
          "(gaussian: its member 0 with that member's std; fixed_sigma: member 0's mean with std 0.2) asked "
          "about three "
          "sets of states: the demonstrations it was fitted on, its own demonstrator driving the 50 test "
          "flows (new "
          "traffic, the same driving), and another driver on the test flows (states off the demonstrations). "
          "Mean std "
          "over the frames per action (target speed / lane change), in the normalised action space; the "
          "held-out NLL "
          "is of the same ensemble refitted on 36 of the 40, on the 4 it did not see (their recorded "
          "actions; lower is "
          "better).\n\n| task | prior | demonstrations | own driver, test flows | off driver, test flows | "
          "off / on "
          "| held-out NLL |\n|---|---|---|---|---|---|---:|\n";
    for (const json& probe : probes) {
      const std::string task = probe.value("task", std::string());
      auto dims_text = [](const json& summary) {
        std::string t;
        for (const auto& d : summary["dims"])
          t += (t.empty() ? "" : " / ") + fmt(d["std_mean"].get<double>(), 3);
        return t;
      };
      const json sets = probe.value("state_sets", json::array());
      for (const char* rule : {"ensemble", "gaussian", "fixed_sigma"}) {
        if (!probe["rules"].contains(rule)) continue;
        const json on = probe["rules"][rule]["demo_states"];
        auto set_text = [&](std::size_t k) {
          return k < sets.size() ? dims_text(sets[k]["rules"][rule]["states"]) : std::string("–");
        };
        // Off the demonstrations against on them, per action.
        std::string ratio = "–";
        if (sets.size() > 1) {
          ratio.clear();
          const json off_dims = sets[1]["rules"][rule]["states"]["dims"];
          for (std::size_t d = 0; d < off_dims.size() && d < on["dims"].size(); ++d)
            ratio += (d ? " / " : "") +
                     fmt(off_dims[d]["std_mean"].get<double>() / on["dims"][d]["std_mean"].get<double>(), 2);
        }
        const json nll =
            probe.contains("heldout") ? probe["heldout"]["nll"].value(rule, json(nullptr)) : json(nullptr);
        md << "| " << task_name(task) << " | " << rule << " | " << dims_text(on) << " | " << set_text(0)
           << " | " << set_text(1) << " | " << ratio << " | "
           << (nll.is_number() ? fmt(nll.get<double>(), 3) : std::string("–")) << " |\n";
      }
      probes_json.push_back({{"task", task}, {"file", probe.value("command", std::string())}});
    }
    md << "\n";
    for (const json& probe : probes) {
      const std::string task = probe.value("task", std::string());
      const std::string base = (fs::path(options.dir) / "figures" / ("priors_" + task)).string();
      auto files = write_prior_probe_figure(base, "What the priors are: " + task_name(task), probe,
                                            step_seconds_of(infos, task));
      if (files.empty()) continue;
      md << "![priors " << task << "](figures/priors_" << task << ".png)\n\n"
         << task_name(task)
         << ": each prior's std along the test-flow episodes (the mean over the episodes still running at "
            "that time); "
            "dashed, the same prior's mean on the demonstrations' states.\n\n";
      site["figures"].push_back("figures/priors_" + task + ".png");
    }
    md << "The probes' commands: ";
    std::vector<std::string> commands;
    for (const json& probe : probes) commands.push_back("`" + probe.value("command", std::string()) + "`");
    md << join(commands, "; ") << ".\n\n";
  }
  site["prior_probes"] = probes_json;
}

void write_fig5(Site& s) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const SiteOptions& options = s.options;
  const Cells& cells = s.cells;
  // Fig. 5: vehicle dynamics of one successful test episode of the paper-protocol policy.
  struct Panel {
    std::string letter, method, task, caption;
  };
  const std::vector<Panel> fig5 = {
      {"a", "value_penalty", "left_turn_aggressive", "value penalty, aggressive expert, left turn"},
      {"b", "value_penalty", "left_turn_conservative", "value penalty, conservative expert, left turn"},
      {"c", "sac", "left_turn_aggressive", "SAC, left turn"},
      {"d", "value_penalty", "roundabout", "value penalty, roundabout"},
      {"e", "sac", "roundabout", "SAC, roundabout"}};
  md << "## Fig. 5: vehicle dynamics\n\nSpeed, acceleration and curvature over one successful test episode "
        "(the first) "
        "of the paper-protocol policy.\n\n";
  for (const auto& panel : fig5) {
    auto it = cells.find({"table2_success_rate_percent", panel.method, panel.task});
    const RunInfo* best = it == cells.end() ? nullptr : protocol_run(it->second.runs);
    const json* episode = nullptr;
    if (best)
      for (const auto& e : best->record->eval["episodes"])
        if (e.value("success", false) && e.contains("dynamics")) {
          episode = &e;
          break;
        }
    if (!episode) {
      md << "- (" << panel.letter << ") " << panel.caption << ": "
         << (best ? "no successful test episode with dynamics" : "not run") << "\n";
      continue;
    }
    std::string base = (fs::path(options.dir) / "figures" / ("fig5" + panel.letter + "_dynamics")).string();
    write_dynamics_figure(base,
                          "(" + panel.letter + ") " + panel.caption + ", seed " +
                              std::to_string(best->record->seed) + ", test flow " +
                              std::to_string(episode->value("flow", -1)),
                          *episode, best->record->eval.value("step_seconds", 0.1));
    md << "- (" << panel.letter << ") " << panel.caption << " (seed " << best->record->seed << ", test flow "
       << episode->value("flow", -1) << ", " << fmt(episode->value("duration_s", 0.0), 1) << " s): ![fig5"
       << panel.letter << "](figures/fig5" << panel.letter << "_dynamics.png)\n";
    site["figures"].push_back("figures/fig5" + panel.letter + "_dynamics.png");
  }
  md << "\n";
}

json write_sample_efficiency(Site& s) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const SiteOptions& options = s.options;
  const Cells& cells = s.cells;
  // The headline claim: the share of SAC's steps ours needs to reach SAC's final training success.
  md << "## Sample efficiency against SAC\n\nRule: SAC's final training success is its mean curve (as drawn "
        "in "
        "Fig. 4) at the last step; ours' step is the first step at which ours' mean curve reaches it. The "
        "paper's "
        "sentence (\"about 30% of SAC's steps\" in the left turn; \"a 60% improvement\" in the roundabout) "
        "reads "
        "two ways, both shown: (1) ours' step as a fraction of SAC's budget, and (2) as a fraction of the "
        "step at "
        "which SAC's own mean curve first reaches its final success, from the same curves. Each has a 95% "
        "bootstrap interval (the runs of both methods resampled, 2,000 times; a resample in which ours never "
        "reaches the target counts as never). The claim \"ours needs fewer steps\" is **supported** under a "
        "reading when its interval lies wholly below 100%, **contradicted** when its lower end is \"not "
        "reached\" (ours does not get there in 97.5% of resamples), inconclusive otherwise; reading (1) is "
        "the rule fixed before the runs, reading (2) was added "
        "after them.\n\n| task | ours | SAC's final success | first step ours reaches it | (1) of SAC's "
        "budget | "
        "95% CI | SAC first reaches it | (2) of SAC's own step | 95% CI |\n"
        "|---|---|---:|---:|---:|---|---:|---:|---|\n";
  json efficiency = json::array();
  for (const auto& [task, tname] : kTasks) {
    auto sac_it = cells.find({"table2_success_rate_percent", "sac", task});
    if (sac_it == cells.end()) continue;
    double budget = 0;
    for (const RunInfo* r : sac_it->second.runs)
      budget = std::max(
          budget, static_cast<double>(r->record->config.value("train", json::object()).value("steps", 0L)));
    if (budget <= 0) continue;
    const int n = 501;
    std::vector<double> grid(n);
    for (int i = 0; i < n; ++i) grid[i] = budget * i / (n - 1);
    auto curves_of = [&](const Cell& cell) {
      std::vector<std::vector<double>> out;
      for (const RunInfo* r : cell.runs) {
        auto points = metrics_points(r->record->dir, true, rolling_window_of(r->record->config));
        if (!points.empty())
          out.push_back(ema_smooth(grid, curve_on_grid(points, grid), options.smooth_steps));
      }
      return out;
    };
    auto sac = curves_of(sac_it->second);
    for (const char* ours : {"value_penalty", "policy_constraint"}) {
      auto it = cells.find({"table2_success_rate_percent", ours, task});
      if (it == cells.end() || sac.empty()) continue;
      const auto ours_curves = curves_of(it->second);
      SampleEfficiency e = sample_efficiency(grid, sac, ours_curves, options.resamples);
      md << "| " << tname << " | " << ours << " | " << fmt(e.target, 2) << " | "
         << (e.reached ? fmt(e.step, 0) : std::string("never (within the budget)")) << " | "
         << (e.reached ? fmt(100 * e.fraction, 0) + "%" : std::string("–")) << " | "
         << (std::isinf(e.low) ? std::string("not reached") : interval(100 * e.low, 100 * e.high, 0) + " %")
         << (e.reached_share < 1 ? " (reached in " + fmt(100 * e.reached_share, 0) + "% of resamples)"
                                 : std::string())
         << " | " << (std::isfinite(e.sac_step) ? fmt(e.sac_step, 0) : std::string("–")) << " | "
         << (std::isnan(e.of_sac_step) ? std::string("–") : fmt(100 * e.of_sac_step, 0) + "%") << " | "
         << (std::isnan(e.of_sac_low)
                 ? std::string("–")
                 : (std::isinf(e.of_sac_low) ? std::string("not reached")
                                             : interval(100 * e.of_sac_low, 100 * e.of_sac_high, 0) + " %"))
         << " |\n";
      efficiency.push_back(
          {{"task", task},
           {"ours", ours},
           {"sac_final", e.target},
           {"reached", e.reached},
           {"step", e.reached ? json(e.step) : json(nullptr)},
           {"fraction", e.reached ? json(e.fraction) : json(nullptr)},
           {"ci95",
            {std::isinf(e.low) ? json(nullptr) : json(e.low),
             std::isinf(e.high) ? json(nullptr) : json(e.high)}},
           {"reached_share", e.reached_share},
           {"sac_step", std::isfinite(e.sac_step) ? json(e.sac_step) : json(nullptr)},
           {"of_sac_step", std::isnan(e.of_sac_step) ? json(nullptr) : json(e.of_sac_step)},
           {"of_sac_step_ci95",
            {std::isnan(e.of_sac_low) || std::isinf(e.of_sac_low) ? json(nullptr) : json(e.of_sac_low),
             std::isnan(e.of_sac_high) || std::isinf(e.of_sac_high) ? json(nullptr) : json(e.of_sac_high)}},
           {"seeds", {{"sac", sac.size()}, {"ours", ours_curves.size()}}}});
    }
  }
  site["sample_efficiency"] = efficiency;
  md << "\n";
  return efficiency;
}

void write_aggregates(Site& s) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const SiteOptions& options = s.options;
  const Cells& cells = s.cells;
  // rliable's aggregates over the tasks of Table 2: probability of improvement and IQM.
  std::map<std::string, std::vector<std::vector<double>>> by_method;
  for (const auto& [row, name] : table_specs()[0].rows)
    for (const auto& [task, tname] : kTasks) {
      auto it = cells.find({"table2_success_rate_percent", row, task});
      std::vector<double> scores;
      if (it != cells.end())
        for (const RunInfo* r : it->second.runs)
          if (r->evaluated) scores.push_back(r->success_percent);
      by_method[row].push_back(scores);
    }
  md << "## Probability of improvement and IQM\n\nOver the tasks each pair has runs on, from every seed's "
        "test success "
        "(rliable's definitions; 95% stratified-bootstrap intervals, runs resampled within each task).\n\n"
        "| ours | baseline | P(ours > baseline) | 95% CI |\n|---|---|---:|---|\n";
  json poi = json::array();
  for (const char* ours : {"value_penalty", "policy_constraint"})
    for (const char* base : {"sac", "ppo", "gail", "bc"}) {
      double p = probability_of_improvement(by_method[ours], by_method[base]);
      if (std::isnan(p)) continue;
      auto ci = probability_of_improvement_ci(by_method[ours], by_method[base], options.resamples);
      md << "| " << ours << " | " << base << " | " << fmt(p, 2) << " | " << interval(ci.first, ci.second, 2)
         << " |\n";
      poi.push_back(
          {{"ours", ours}, {"baseline", base}, {"probability", p}, {"ci95", {ci.first, ci.second}}});
    }
  md << "\n| method | tasks | IQM of test success (%) | 95% CI |\n|---|---:|---:|---|\n";
  json iqm = json::array();
  for (const auto& [row, name] : table_specs()[0].rows) {
    std::vector<double> pooled;
    int tasks = 0;
    for (const auto& s : by_method[row]) {
      pooled.insert(pooled.end(), s.begin(), s.end());
      tasks += !s.empty();
    }
    if (pooled.empty()) continue;
    auto ci = interquartile_mean_ci(by_method[row], options.resamples);
    double value = interquartile_mean(pooled);
    md << "| " << name << " | " << tasks << " | " << fmt(value, 1) << " | "
       << interval(ci.first, ci.second, 1) << " |\n";
    iqm.push_back({{"method", row}, {"tasks", tasks}, {"iqm", value}, {"ci95", {ci.first, ci.second}}});
  }
  site["probability_of_improvement"] = poi;
  site["iqm"] = iqm;
  md << "\n";
  // Beyond the paper: each ablation pair of Tables 4 and 5 over the tasks it has runs on.
  md << "Tables 4 and 5's pairs, over the tasks each pair has runs on (the same definitions):\n\n| table | "
        "row | "
        "against | tasks | P(row > against) | 95% CI |\n|---|---|---|---:|---:|---|\n";
  json ablation_poi = json::array();
  for (std::size_t t = 1; t < table_specs().size(); ++t) {
    const TableSpec& spec = table_specs()[t];
    const std::string table = spec.title.substr(0, spec.title.find(':'));
    std::map<std::string, std::vector<std::vector<double>>> by_row;
    for (const auto& [row, name] : spec.rows)
      for (const auto& [task, tname] : kTasks) {
        auto it = cells.find({spec.key, row, task});
        std::vector<double> scores;
        if (it != cells.end())
          for (const RunInfo* r : it->second.runs)
            if (r->evaluated) scores.push_back(r->success_percent);
        by_row[row].push_back(scores);
      }
    for (std::size_t i = spec.rows.size(); i-- > 1;)
      for (std::size_t j = i; j-- > 0;) {
        const std::string a = spec.rows[i].first, b = spec.rows[j].first;
        int tasks = 0;
        for (std::size_t k = 0; k < kTasks.size(); ++k)
          tasks += !by_row[a][k].empty() && !by_row[b][k].empty();
        const double prob = probability_of_improvement(by_row[a], by_row[b]);
        if (std::isnan(prob)) {
          md << "| " << table << " | " << a << " | " << b << " | 0 | not run | – |\n";
          continue;
        }
        auto ci = probability_of_improvement_ci(by_row[a], by_row[b], options.resamples);
        md << "| " << table << " | " << a << " | " << b << " | " << tasks << " | " << fmt(prob, 2) << " | "
           << interval(ci.first, ci.second, 2) << " |\n";
        ablation_poi.push_back({{"table", spec.key},
                                {"row", a},
                                {"against", b},
                                {"tasks", tasks},
                                {"probability", prob},
                                {"ci95", {ci.first, ci.second}}});
      }
  }
  site["ablation_probability_of_improvement"] = ablation_poi;
  md << "\n";
}

// What the claims' rows share: the page, the rows so far, and the numbers each claim reads.
struct ClaimTable {
  explicit ClaimTable(Site& site) : s(site) {}
  Site& s;
  json claims = json::array();

  json cell_of(const std::string& row, const std::string& task) const {
    return s.numbers_of("table2_success_rate_percent", row, task);
  }
  static std::pair<double, double> seeds_ci(const json& c) {
    if (c.is_null() || !c.contains("seeds_ci95")) return {std::nan(""), std::nan("")};
    return {c["seeds_ci95"][0].get<double>(), c["seeds_ci95"][1].get<double>()};
  }
  static std::pair<double, double> protocol_ci(const json& c) {
    if (c.is_null() || !c.contains("protocol")) return {std::nan(""), std::nan("")};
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
  // Table 3's numbers. Over seeds: a bootstrap over the seeds' mean durations; by the paper
  // protocol: a bootstrap over its policy's successful test episodes (the paper's Table 3 is that).
  std::vector<const RunInfo*> runs_of(const std::string& row, const std::string& task) const {
    auto it = s.cells.find({"table2_success_rate_percent", row, task});
    return it == s.cells.end() ? std::vector<const RunInfo*>{} : it->second.runs;
  }
  std::vector<double> seed_durations(const std::string& row, const std::string& task) const {
    std::vector<double> v;
    for (const RunInfo* r : runs_of(row, task))
      if (!r->durations.empty()) v.push_back(mean_of(r->durations));
    return v;
  }
  std::vector<double> protocol_durations(const std::string& row, const std::string& task) const {
    const RunInfo* best = protocol_run(runs_of(row, task));
    return best ? best->durations : std::vector<double>{};
  }
  std::pair<double, double> ci_of(const std::vector<double>& v) const {
    return v.empty() ? std::pair<double, double>{std::nan(""), std::nan("")}
                     : stratified_bootstrap_ci({v}, s.options.resamples);
  }
  static std::string seconds(std::pair<double, double> ci) {
    return std::isnan(ci.first) ? std::string("not run") : interval(ci.first, ci.second, 2) + " s";
  }
  static std::string where(const std::string& a_task, const std::string& b_task) {
    return a_task == b_task ? task_name(a_task) : task_name(a_task) + " vs " + task_name(b_task);
  }
};

void success_claims(ClaimTable& ct) {
  Site& s = ct.s;
  std::ostringstream& md = s.md;
  json& claims = ct.claims;
  // The paper's claims per task, in its words (Section V.B-C): "value penalty and policy
  // constraint perform equally well" in the left turn, "the value penalty method is more
  // favorable" in the roundabout, ours "the highest testing success rate in all three", "the
  // simple behavioral cloning method can outperform GAIL and PPO"; sac > bc and ppo > gail are
  // Table 2's order. An empty task list is every task.
  struct SuccessClaim {
    std::string a, b;
    bool or_equal;
    std::vector<std::string> tasks;
  };
  const std::vector<SuccessClaim> success_claims = {
      {"value_penalty", "policy_constraint", true, kLeftTurns},
      {"value_penalty", "policy_constraint", false, {"roundabout"}},
      {"value_penalty", "sac", false, {}},
      {"policy_constraint", "sac", false, {}},
      {"sac", "bc", false, {}},
      {"bc", "ppo", false, {}},
      {"bc", "gail", false, {}},
      {"ppo", "gail", false, {}}};
  auto applies = [](const std::vector<std::string>& tasks, const std::string& task) {
    return tasks.empty() || std::find(tasks.begin(), tasks.end(), task) != tasks.end();
  };
  for (const auto& [task, tname] : kTasks)
    for (const auto& claim : success_claims) {
      if (!applies(claim.tasks, task)) continue;
      const std::string &a = claim.a, &b = claim.b;
      const bool or_equal = claim.or_equal;
      json ca = ct.cell_of(a, task), cb = ct.cell_of(b, task);
      const std::size_t na = ct.seeds_of(ca), nb = ct.seeds_of(cb);
      std::string v1 = ct.unless_draws(seeds_verdict(ct.seeds_ci(ca), ct.seeds_ci(cb), or_equal, na, nb),
                                       {{ca, a}, {cb, b}}),
                  v2 = verdict(ct.protocol_ci(ca), ct.protocol_ci(cb), or_equal);
      auto show = [&](const std::string& m, std::pair<double, double> ci) {
        return m + " " + (std::isnan(ci.first) ? std::string("not run") : interval(ci.first, ci.second, 1));
      };
      md << "| test success " << a << (or_equal ? " >= " : " > ") << b << " | " << tname << " | "
         << show(a, ct.seeds_ci(ca)) << " | " << show(b, ct.seeds_ci(cb)) << " | " << v1 << " | " << v2
         << " |\n";
      claims.push_back({{"claim", a + (or_equal ? " >= " : " > ") + b},
                        {"task", task},
                        {"verdict_seeds", v1},
                        {"verdict_protocol", v2}});
    }
}

void duration_claims(ClaimTable& ct) {
  Site& s = ct.s;
  std::ostringstream& md = s.md;
  const SiteOptions& options = s.options;
  const json& paper = s.paper;
  json& claims = ct.claims;
  // "A's successful episodes are longer than B's": SAC's are "significantly shorter than other
  // methods" in the left turn; in the roundabout GAIL's and PPO's are "much longer than SAC and
  // our proposed method", and SAC "requires a longer time to finish compared to our proposed
  // method"; "the duration of the driving policies with conservative driving behavior is four to
  // five seconds longer than that of aggressive behavior" (ours and BC, which copy the expert).
  struct DurationClaim {
    std::string a, a_task, b, b_task;
  };
  std::vector<DurationClaim> longer;
  for (const char* m : {"value_penalty", "policy_constraint", "bc", "ppo", "gail"})
    longer.push_back({m, "left_turn_aggressive", "sac", "left_turn_aggressive"});
  // The conservative column's SAC and PPO are the aggressive column's runs: PPO is not asked twice.
  for (const char* m : {"value_penalty", "policy_constraint", "bc", "gail"})
    longer.push_back({m, "left_turn_conservative", "sac", "left_turn_conservative"});
  for (const char* m : {"value_penalty", "policy_constraint", "bc"})
    longer.push_back({m, "left_turn_conservative", m, "left_turn_aggressive"});
  for (const auto& [a, b] : std::vector<std::pair<std::string, std::string>>{{"ppo", "sac"},
                                                                             {"gail", "sac"},
                                                                             {"ppo", "value_penalty"},
                                                                             {"gail", "value_penalty"},
                                                                             {"sac", "value_penalty"},
                                                                             {"sac", "policy_constraint"}})
    longer.push_back({a, "roundabout", b, "roundabout"});
  for (const auto& c : longer) {
    const json ca = ct.cell_of(c.a, c.a_task), cb = ct.cell_of(c.b, c.b_task);
    const auto sa = ct.seed_durations(c.a, c.a_task), sb = ct.seed_durations(c.b, c.b_task);
    const std::string v1 = ct.unless_draws(
        seeds_verdict(ct.ci_of(sa), ct.ci_of(sb), false, sa.size(), sb.size()), {{ca, c.a}, {cb, c.b}});
    const std::string v2 = verdict(ct.ci_of(ct.protocol_durations(c.a, c.a_task)),
                                   ct.ci_of(ct.protocol_durations(c.b, c.b_task)), false);
    const std::string text = c.a_task == c.b_task ? c.a + "'s longer than " + c.b + "'s"
                                                  : c.a + "'s in " + task_name(c.a_task) +
                                                        " longer than in " + task_name(c.b_task);
    md << "| successful episodes: " << text << " (Table 3) | " << ct.where(c.a_task, c.b_task) << " | " << c.a
       << " " << ct.seconds(ct.ci_of(sa)) << " | " << c.b << " " << ct.seconds(ct.ci_of(sb)) << " | " << v1
       << " | " << v2 << " |\n";
    claims.push_back({{"claim", "duration " + c.a + " > " + c.b},
                      {"task", c.a_task},
                      {"against_task", c.b_task},
                      {"verdict_seeds", v1},
                      {"verdict_protocol", v2}});
  }
  // "Four to five seconds longer": the difference of the two columns' mean durations in [4, 5] s.
  auto minus = [](double x, double y) { return x - y; };
  auto paper_difference = [&](const std::string& m) {
    const json c = paper_cell(paper, "table3_duration_seconds_mean_sd", m, "left_turn_conservative"),
               a = paper_cell(paper, "table3_duration_seconds_mean_sd", m, "left_turn_aggressive");
    return c.is_array() && a.is_array() ? fmt(c[0].get<double>() - a[0].get<double>(), 2) + " s"
                                        : std::string("–");
  };
  for (const char* m : {"value_penalty", "policy_constraint", "bc"}) {
    const json ca = ct.cell_of(m, "left_turn_conservative"), cb = ct.cell_of(m, "left_turn_aggressive");
    const auto sa = ct.seed_durations(m, "left_turn_conservative"),
               sb = ct.seed_durations(m, "left_turn_aggressive");
    const auto d1 = two_sample_ci(sa, sb, minus, options.resamples);
    const auto d2 = two_sample_ci(ct.protocol_durations(m, "left_turn_conservative"),
                                  ct.protocol_durations(m, "left_turn_aggressive"), minus, options.resamples);
    std::string v1 = band_verdict(d1, 4.0, 5.0);
    if (v1 != "not run" && std::min(sa.size(), sb.size()) < kMinSeedsForAVerdict)
      v1 = "too few seeds (n=" + std::to_string(sa.size()) + " vs " + std::to_string(sb.size()) + ")";
    v1 = ct.unless_draws(v1, {{ca, m}, {cb, m}});
    const std::string v2 = band_verdict(d2, 4.0, 5.0);
    md << "| successful episodes: " << m
       << "'s in Left turn (C) longer than in Left turn (A) by 4-5 s (Table 3) | "
       << ct.where("left_turn_conservative", "left_turn_aggressive") << " | "
       << (std::isnan(d1.first) && std::isnan(d2.first)
               ? std::string("not run")
               : "difference " + ct.seconds(d1) + " (paper protocol " + ct.seconds(d2) + ")")
       << " | paper " << paper_difference(m) << " | " << v1 << " | " << v2 << " |\n";
    claims.push_back({{"claim", std::string("duration ") + m + " (C) - (A) in [4, 5] s"},
                      {"task", "left_turn_conservative"},
                      {"verdict_seeds", v1},
                      {"verdict_protocol", v2}});
  }
}

void expert_time_claims(ClaimTable& ct) {
  Site& s = ct.s;
  std::ostringstream& md = s.md;
  const SiteOptions& options = s.options;
  const std::map<std::string, std::vector<double>>& demo_durations = s.demo_durations;
  json& claims = ct.claims;
  // "Our method can learn from a human expert": ours' successful episodes within 15% of the
  // demonstrations' mean time (the ratio of the means, both resampled).
  auto ratio = [](double x, double y) { return x / y; };
  for (const auto& [task, tname] : kTasks)
    for (const char* m : {"value_penalty", "policy_constraint"}) {
      auto found = demo_durations.find(task);
      const std::vector<double> demos = found == demo_durations.end() ? std::vector<double>{} : found->second;
      const auto sa = ct.seed_durations(m, task);
      const auto r1 = two_sample_ci(sa, demos, ratio, options.resamples);
      const auto r2 = two_sample_ci(ct.protocol_durations(m, task), demos, ratio, options.resamples);
      std::string v1 = band_verdict(r1, 0.85, 1.15);
      if (v1 != "not run" && sa.size() < kMinSeedsForAVerdict)
        v1 = "too few seeds (n=" + std::to_string(sa.size()) + ")";
      const std::string v2 = band_verdict(r2, 0.85, 1.15);
      auto pct = [](std::pair<double, double> ci) {
        return std::isnan(ci.first) ? std::string("–") : interval(100 * ci.first, 100 * ci.second, 0) + " %";
      };
      md << "| successful episodes: " << m << "'s within 15% of the demonstrations' time (Table 3) | "
         << tname << " | "
         << (std::isnan(r1.first) && std::isnan(r2.first)
                 ? std::string("not run")
                 : "ratio " + pct(r1) + " (paper protocol " + pct(r2) + ")")
         << " | demonstrations "
         << (demos.empty() ? std::string("not recorded") : fmt(mean_of(demos), 2) + " s") << " | " << v1
         << " | " << v2 << " |\n";
      claims.push_back({{"claim", std::string("duration ") + m + " within 15% of the demonstrations'"},
                        {"task", task},
                        {"verdict_seeds", v1},
                        {"verdict_protocol", v2}});
    }
}

void collision_claims(ClaimTable& ct) {
  Site& s = ct.s;
  std::ostringstream& md = s.md;
  json& claims = ct.claims;
  // "The behavior of SAC is much more aggressive ... more collisions happen in the intersection":
  // the share of test episodes that end in a collision, SAC's above ours' (left turns; where in
  // the junction is not recorded: the table of outcomes gives when).
  for (const auto& task : kLeftTurns)
    for (const char* m : {"value_penalty", "policy_constraint"}) {
      const auto sac_runs = ct.runs_of("sac", task), our_runs = ct.runs_of(m, task);
      auto per_seed = [](const std::vector<const RunInfo*>& runs) {
        std::vector<double> v;
        for (const RunInfo* r : runs)
          if (r->evaluated && r->episodes > 0) v.push_back(100.0 * r->collisions / r->episodes);
        return v;
      };
      auto protocol = [](const std::vector<const RunInfo*>& runs) {
        const RunInfo* best = protocol_run(runs);
        if (!best) return std::pair<double, double>{std::nan(""), std::nan("")};
        auto w = wilson_interval(best->collisions, best->episodes);
        return std::pair<double, double>{100 * w.first, 100 * w.second};
      };
      const auto sa = per_seed(sac_runs), sb = per_seed(our_runs);
      const std::string v1 = seeds_verdict(ct.ci_of(sa), ct.ci_of(sb), false, sa.size(), sb.size());
      const std::string v2 = verdict(protocol(sac_runs), protocol(our_runs), false);
      auto show = [&](const std::string& who, const std::vector<double>& v) {
        return who + " " +
               (v.empty() ? std::string("not run")
                          : interval(ct.ci_of(v).first, ct.ci_of(v).second, 1) + " %");
      };
      md << "| test episodes ending in a collision: sac's share above " << m << "'s | " << task_name(task)
         << " | " << show("sac", sa) << " | " << show(m, sb) << " | " << v1 << " | " << v2 << " |\n";
      claims.push_back({{"claim", std::string("collisions sac > ") + m},
                        {"task", task},
                        {"verdict_seeds", v1},
                        {"verdict_protocol", v2}});
    }
}

void ablation_claims(ClaimTable& ct) {
  Site& s = ct.s;
  std::ostringstream& md = s.md;
  const SiteOptions& options = s.options;
  const json& paper = s.paper;
  json& claims = ct.claims;
  auto numbers_of = [&](const std::string& table, const std::string& row, const std::string& task) {
    return s.numbers_of(table, row, task);
  };
  // Tables 4 and 5 (Section V.D): "using the ensemble expert policy with both policy and model
  // uncertainty estimations, as well as increasing training examples, can lead to better
  // performance, especially for more difficult tasks". Each row at least the one below it
  // (Table 4 (A) has ensemble = gaussian, so ">="), per task; and the gap between a table's ends
  // wider in the roundabout than in the aggressive left turn: the difference of the two tasks'
  // differences, its interval from resampling the four cells' seeds (or, for the paper protocol,
  // their policies' test episodes) apart, supported when wholly above 0.
  auto ablation_label = [](const TableSpec& spec, const std::string& row) {
    return spec.key == "table5_demo_count_success_percent" ? row + " demonstrations" : row;
  };
  for (std::size_t t = 1; t < table_specs().size(); ++t) {
    const TableSpec& spec = table_specs()[t];
    const std::string table = spec.title.substr(0, spec.title.find(':'));
    for (const auto& [task, tname] : kTasks)
      for (std::size_t i = spec.rows.size() - 1; i >= 1; --i) {
        const std::string a = spec.rows[i].first, b = spec.rows[i - 1].first;
        const json ca = numbers_of(spec.key, a, task), cb = numbers_of(spec.key, b, task);
        const std::string v1 = seeds_verdict(ct.seeds_ci(ca), ct.seeds_ci(cb), true, ct.seeds_of(ca),
                                             ct.seeds_of(cb)),
                          v2 = verdict(ct.protocol_ci(ca), ct.protocol_ci(cb), true);
        auto show = [&](const std::string& m, std::pair<double, double> ci) {
          return m + " " + (std::isnan(ci.first) ? std::string("not run") : interval(ci.first, ci.second, 1));
        };
        md << "| test success (" << table << ") " << ablation_label(spec, a)
           << " >= " << ablation_label(spec, b) << " | " << tname << " | " << show(a, ct.seeds_ci(ca))
           << " | " << show(b, ct.seeds_ci(cb)) << " | " << v1 << " | " << v2 << " |\n";
        claims.push_back({{"claim", table + " " + a + " >= " + b},
                          {"task", task},
                          {"verdict_seeds", v1},
                          {"verdict_protocol", v2}});
      }
    const std::string top = spec.rows.back().first, bottom = spec.rows.front().first;
    const std::string hard = "roundabout", easy = "left_turn_aggressive";
    const json cells4[] = {numbers_of(spec.key, top, hard), numbers_of(spec.key, bottom, hard),
                           numbers_of(spec.key, top, easy), numbers_of(spec.key, bottom, easy)};
    std::vector<std::vector<double>> seeds, episodes;
    std::size_t fewest = SIZE_MAX;
    for (const json& c : cells4) {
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
    const auto d1 = resampled_means_ci(seeds, gap_growth, options.resamples);
    const auto d2 = resampled_means_ci(episodes, gap_growth, options.resamples);
    auto above_zero = [](std::pair<double, double> ci) -> std::string {
      if (std::isnan(ci.first)) return "not run";
      return ci.first > 0 ? "**supported**" : ci.second < 0 ? "**contradicted**" : "inconclusive";
    };
    std::string v1 = above_zero(d1);
    if (v1 != "not run" && fewest < kMinSeedsForAVerdict)
      v1 = "too few seeds (n=" + std::to_string(fewest) + " in a cell)";
    const std::string v2 = above_zero(d2);
    std::string paper_gap = "–";
    const json p[] = {paper_cell(paper, spec.key, top, hard), paper_cell(paper, spec.key, bottom, hard),
                      paper_cell(paper, spec.key, top, easy), paper_cell(paper, spec.key, bottom, easy)};
    if (p[0].is_number() && p[1].is_number() && p[2].is_number() && p[3].is_number())
      paper_gap =
          fmt((p[0].get<double>() - p[1].get<double>()) - (p[2].get<double>() - p[3].get<double>()), 0) +
          " points";
    md << "| " << table << ": " << ablation_label(spec, top) << " minus " << ablation_label(spec, bottom)
       << " wider in the roundabout than in the left turn (A) | Roundabout vs Left turn (A) | "
       << (std::isnan(d1.first) && std::isnan(d2.first)
               ? std::string("not run")
               : "difference of differences " +
                     (std::isnan(d1.first) ? std::string("not run") : interval(d1.first, d1.second, 1)) +
                     " points (paper protocol " +
                     (std::isnan(d2.first) ? std::string("not run") : interval(d2.first, d2.second, 1)) + ")")
       << " | paper " << paper_gap << " | " << v1 << " | " << v2 << " |\n";
    claims.push_back({{"claim", table + " " + top + " - " + bottom + " grows with difficulty"},
                      {"task", hard},
                      {"against_task", easy},
                      {"verdict_seeds", v1},
                      {"verdict_protocol", v2}});
  }
}

void efficiency_claims(ClaimTable& ct, const json& efficiency) {
  Site& s = ct.s;
  std::ostringstream& md = s.md;
  json& claims = ct.claims;
  for (const auto& e : efficiency) {
    // Either reading: supported when ours gets there in fewer steps in 97.5% of resamples (the
    // interval's upper end below 1), contradicted when it does not get there at all in 97.5% of
    // them (the lower end "not reached"); like every verdict over seeds, only with at least
    // kMinSeedsForAVerdict on each side (one seed each resamples to an interval of width zero).
    const std::size_t n_sac = e["seeds"]["sac"], n_ours = e["seeds"]["ours"];
    auto efficiency_verdict = [&](const json& ci) -> std::string {
      if (std::min(n_sac, n_ours) < kMinSeedsForAVerdict)
        return "too few seeds (n=" + std::to_string(n_ours) + " vs " + std::to_string(n_sac) + ")";
      if (ci[1].is_number() && ci[1].get<double>() < 1.0) return "**supported**";
      return ci[0].is_null() ? "**contradicted**" : "inconclusive";
    };
    const std::string v = efficiency_verdict(e["ci95"]);
    std::string task = e["task"], tname = task;
    for (const auto& t : kTasks)
      if (t.first == task) tname = t.second;
    md << "| " << e["ours"].get<std::string>()
       << " reaches SAC's final training success in fewer steps (reading 1; paper: ~30% "
       << "left turn) | " << tname << " | fraction "
       << (e["reached"].get<bool>() ? fmt(100 * e["fraction"].get<double>(), 0) + "%" : std::string("never"))
       << " | – | " << v << " | – |\n";
    claims.push_back({{"claim", e["ours"].get<std::string>() + " sample efficiency"},
                      {"task", task},
                      {"verdict_seeds", v}});
    // Reading (2): against the step at which SAC itself first reaches its final success.
    const std::string v2 = efficiency_verdict(e["of_sac_step_ci95"]);
    md << "| " << e["ours"].get<std::string>()
       << " reaches it in fewer steps than SAC itself first did (reading 2) | " << tname << " | fraction "
       << (e["of_sac_step"].is_number() ? fmt(100 * e["of_sac_step"].get<double>(), 0) + "%"
                                        : std::string("never"))
       << " | – | " << v2 << " | – |\n";
    claims.push_back({{"claim", e["ours"].get<std::string>() + " sample efficiency (reading 2)"},
                      {"task", task},
                      {"verdict_seeds", v2}});
  }
}

// The paper's claims, judged by the rule the section states from the numbers on this page.
void write_claims(Site& s, const json& efficiency) {
  std::ostringstream& md = s.md;
  md << "## The paper's claims against these runs\n\n"
     << "Rule: \"A > B\" is **supported** when A's 95% interval lies wholly above B's, "
        "**contradicted** when wholly below, inconclusive otherwise; \"A >= B\" is contradicted only when "
        "A's lies "
        "wholly below. Success: the robust intervals (bootstrap over seeds) and, beside, the paper "
        "protocol's "
        "(Wilson, the best run's 50 test episodes). Durations: bootstrap over the seeds' mean durations and, "
        "beside, "
        "over the paper-protocol policy's successful episodes. A claim that a number lies in a band (\"four "
        "to five "
        "seconds longer\"; \"within 15% of the demonstrations' time\", the tolerance the demonstrators are "
        "held to) "
        "is supported when its interval lies wholly inside the band, contradicted when wholly outside. A "
        "verdict "
        "over seeds needs at least "
     << kMinSeedsForAVerdict
     << " seeds on each side (a bootstrap over one seed is an interval of width zero); BC, one policy per "
        "task "
        "whose runs are test draws of it, is judged by the paper-protocol verdict alone (no seeds verdict). "
        "When it was fixed: the interval rule, the \"A >= B\" reading and the sample-efficiency rule came "
        "with "
        "the results site (2454bf9, 2026-12-15), before the first run was recorded (2026-12-17); the "
        "two-seeds "
        "clause came with the first results (cb440c2, 2026-12-17), after a one-seed comparison had "
        "\"separated\"; "
        "the BC clause's wording and the second sample-efficiency reading on 2026-12-23, after them. The "
        "claims per "
        "task in the paper's words (value penalty above policy constraint in the roundabout, above SAC "
        "everywhere; BC "
        "above GAIL; Table 3's durations, bands and collisions, with a paper-protocol verdict on durations) "
        "came on "
        "2026-12-23, after the roundabout's first seed and before any run of ours in the conservative left "
        "turn; "
        "they replaced a duration claim that read the roundabout the wrong way round (the paper has SAC "
        "slower than "
        "ours there). Tables 4 and 5's claims (each row at least the one below it; the gap between a table's "
        "ends "
        "wider in the roundabout than in the aggressive left turn, supported when the interval of the "
        "difference of "
        "the two tasks' differences lies wholly above 0) came on 2026-12-23, before any of their runs.\n\n"
     << "| claim | task | A | B | verdict (seeds) | verdict (paper protocol) |\n|---|---|---|---|---|---|\n";
  ClaimTable t(s);
  success_claims(t);
  duration_claims(t);
  expert_time_claims(t);
  collision_claims(t);
  ablation_claims(t);
  efficiency_claims(t, efficiency);
  s.site["claims"] = t.claims;
  md << "\n";
}

// The notes the ledger keeps, and the training diagnostics of Table 2's runs.
void write_diagnostics_and_notes(Site& s) {
  std::ostringstream& md = s.md;
  json& site = s.site;
  const SiteOptions& options = s.options;
  const Cells& cells = s.cells;
  // Training diagnostics of Table 2's runs: KL to the prior and the multiplier / temperature.
  std::vector<CurvePanel> kl, multiplier;
  for (const auto& [task, tname] : kTasks) {
    CurvePanel k{tname + ": KL(agent || prior)", "KL (batch mean)", false, true, {}, 0};
    CurvePanel m{tname + ": lambda / temperature", "lambda (PC), temperature (SAC)", false, true, {}, 0};
    for (const auto& [row, name] : table_specs()[0].rows) {
      auto it = cells.find({"table2_success_rate_percent", row, task});
      if (it == cells.end()) continue;
      for (const RunInfo* r : it->second.runs) {
        auto kv = updates_column(r->record->dir, "kl");
        if (!kv.empty()) k.by_method[row].push_back(kv);
        auto mv = multiplier_points(r->record->dir);
        if (!mv.empty()) m.by_method[row].push_back(mv);
      }
    }
    kl.push_back(k);
    multiplier.push_back(m);
  }
  bool notes_title = false;
  for (const auto& file : options.notes_files) {
    std::error_code ec;
    if (!fs::exists(file, ec)) continue;
    if (!notes_title)
      md << "## Why: where these runs and the paper differ\n\nWritten by hand in " << file
         << " (kept with the ledger and shown here as it is); its numbers are quoted from this page and from "
            "the "
         << "recorded runs' files.\n\n";
    notes_title = true;
    md << read_text_file(file) << "\n";
  }
  md << "## Training diagnostics\n\n";
  for (auto& [name, panels, caption] :
       std::vector<std::tuple<std::string, std::vector<CurvePanel>, std::string>>{
           {"diagnostics_kl", kl,
            "KL divergence of the agent's policy from the expert prior on its training batches"},
           {"diagnostics_multiplier", multiplier,
            "the policy constraint's Lagrange multiplier lambda and SAC's entropy temperature"}}) {
    auto files =
        write_curve_panels((fs::path(options.dir) / "figures" / name).string(), panels, options.smooth_steps);
    if (files.empty()) {
      md << "- " << caption << ": no runs report it yet\n";
      continue;
    }
    md << caption << " (updates.csv, averaged every 100 updates; EMA and band as in Fig. 4):\n\n![" << name
       << "](figures/" << name << ".png)\n\n";
    site["figures"].push_back("figures/" + name + ".png");
  }
}

}  // namespace

json write_results_site(const std::vector<RunRecord>& records, const json& paper,
                        const SiteOptions& options) {
  fs::create_directories(fs::path(options.dir) / "figures");
  Site s(paper, options);
  s.infos.reserve(records.size());
  for (const auto& r : records) s.infos.push_back(info_of(r));
  for (const auto& info : s.infos)
    s.cells[{info.record->paper_table, info.record->paper_row, info.record->paper_task}].runs.push_back(
        &info);
  for (const auto& [key, cell] : s.cells)
    s.cell_numbers[key] = cell_json(cell, paper, std::get<0>(key), std::get<1>(key), std::get<2>(key));
  s.stage_records = read_stage_records(options.stage_record_dirs);
  s.demo_durations = demonstration_durations(s.stage_records, s.infos);

  s.md << "# Results\n\n"
       << "Generated by `" << options.command << "` from the results ledger; do not edit by hand. "
       << "The ledger and the workflow that fills it are described at the end of this page.\n\n";
  write_header(s);
  write_tables(s);
  write_prior_probes(s);
  write_fig5(s);
  const json efficiency = write_sample_efficiency(s);
  write_aggregates(s);
  write_claims(s, efficiency);
  write_diagnostics_and_notes(s);
  write_speed_section(s.md, s.site, s.distinct_runs, s.stage_records);
  s.md << options.appendix;
  write_text_file((fs::path(options.dir) / "README.md").string(), s.md.str());
  write_json_file((fs::path(options.dir) / "results.json").string(), s.site);
  return s.site;
}

}  // namespace priorlab
