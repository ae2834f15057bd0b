#include "search/search.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "execution/folder_lock.h"
#include "execution/process.h"
#include "experiment/plan.h"
#include "priorlab/user_error.h"
#include "records/records.h"
#include "reporting/plots.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

const std::string& optuna_bridge_text();  // search_embedded.cpp (from optuna_bridge.py)

namespace {

std::string dotted_pointer(const std::string& path) { return "/sweep/search/parameters/" + path; }

// A trial's sweep.list: its settings over each of the manifest's own list entries (or alone).
json trial_list(const json& params, const json& own_list) {
  json list = json::array();
  if (!own_list.is_array() || own_list.empty()) {
    list.push_back(params);
    return list;
  }
  for (const auto& entry : own_list) {
    json e = entry;
    for (auto it = params.begin(); it != params.end(); ++it) e[it.key()] = it.value();
    list.push_back(e);
  }
  return list;
}

// Whether a run of the plan is one of the trial's: it has each of the trial's settings.
bool run_of_trial(const RunSpec& run, const json& params) {
  for (auto it = params.begin(); it != params.end(); ++it)
    if (!run.overrides.contains(it.key()) || run.overrides[it.key()] != it.value()) return false;
  return true;
}

// A stage of the run that needs nothing more: finished in the output folder, or in the ledger.
bool stage_done(const Stage& s) { return s.state == StageState::recorded || stage_finished(s); }

// The first of the run's stages that is not done, or null.
const Stage* unfinished_stage(const Plan& plan, int run) {
  for (const auto& s : plan.stages)
    if (std::find(s.runs.begin(), s.runs.end(), run) != s.runs.end() && !stage_done(s)) return &s;
  return nullptr;
}

// Why that stage did not finish: the failure the runner (or the stage) recorded for it.
std::string stage_failure(const Stage& s) {
  try {
    const json st = read_stage_status(s.dir, to_string(s.kind));
    if (st.value("status", std::string()) == "failed" && st["error"].is_string())
      return std::string(to_string(s.kind)) + ": " + st["error"].get<std::string>();
  } catch (const std::exception&) {
  }
  return std::string(to_string(s.kind)) + " stage did not finish (log: " + s.dir + "/log.txt)";
}

// A trial's runs in a plan: their indices, each one's train stage (-1: none), and all their train
// and eval stages.
struct TrialRuns {
  std::vector<int> runs, train_stages, stages;
};

TrialRuns trial_runs(const Plan& plan, const json& params) {
  TrialRuns t;
  for (std::size_t i = 0; i < plan.runs.size(); ++i)
    if (run_of_trial(plan.runs[i], params)) t.runs.push_back(static_cast<int>(i));
  t.train_stages.assign(t.runs.size(), -1);
  for (std::size_t k = 0; k < plan.stages.size(); ++k) {
    const Stage& s = plan.stages[k];
    if (s.kind != StageKind::train && s.kind != StageKind::eval) continue;
    bool of_trial = false;
    for (std::size_t j = 0; j < t.runs.size(); ++j)
      if (std::find(s.runs.begin(), s.runs.end(), t.runs[j]) != s.runs.end()) {
        of_trial = true;
        if (s.kind == StageKind::train) t.train_stages[j] = static_cast<int>(k);
      }
    if (of_trial) t.stages.push_back(static_cast<int>(k));
  }
  return t;
}

// The trial's curve as its runs' folders have it now. A run's episodes up to its last recorded
// one are all known (metrics.csv is written in order), and all of a finished run's; a run not yet
// started has none.
json trial_curve(const Plan& plan, const TrialRuns& t, const SearchSpec& spec, const std::set<int>& running) {
  std::vector<std::vector<std::pair<double, double>>> points;
  std::vector<long> reachable;
  for (std::size_t j = 0; j < t.runs.size(); ++j) {
    const int r = t.runs[j], k = t.train_stages[j];
    const Stage* train = k >= 0 ? &plan.stages[k] : nullptr;
    points.push_back(metrics_points(plan.run_dirs[r], false));
    // Steps before the run's last: at its end the trial is scored by its objective, not pruned.
    const long total = plan.runs[r].config["train"].value("steps", 0L);
    long reach = 0;
    if (train && stage_done(*train))
      reach = total - 1;
    else if (train && !points.back().empty() && (running.count(k) || train->state == StageState::partial))
      reach = static_cast<long>(points.back().back().first);
    reachable.push_back(std::min(reach, total - 1));
  }
  json curve = json::array();
  for (const auto& [step, value] : training_curve(points, reachable, spec.prune_interval, spec.window))
    curve.push_back({step, value});
  return curve;
}

// Marks a pruned trial's stages in their folders, so that `priorlab status` says pruned (and at
// which step) where it would say interrupted or todo.
void mark_pruned(const Plan& plan, const TrialRuns& t, const SearchSpec& spec, int number, long step) {
  for (int k : t.stages) {
    const Stage& s = plan.stages[k];
    if (stage_finished(s)) continue;
    try {
      update_stage_status(s.dir, to_string(s.kind),
                          {{"key", s.key},
                           {"status", "pruned"},
                           {"ended", now_iso8601()},
                           {"pruned", {{"study", spec.study}, {"trial", number}, {"step", step}}}});
    } catch (const std::exception&) {
    }
  }
}

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

json worker_identity() {
  json w = {{"pid", static_cast<long>(::getpid())}};
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) == 0) w["host"] = std::string(host);
  // A Slurm array task keeps its identity when requeued (a new process, maybe another node).
  const char* job = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
  if (job && task)
    w["slurm"] = std::string(job) + "_" + task;
  else if (const char* id = std::getenv("SLURM_JOB_ID"))
    w["slurm"] = std::string(id);
  return w;
}

}  // namespace

bool search_spec(const Manifest& manifest, const std::string& out_dir, SearchSpec* spec) {
  const json& doc = manifest.document;
  if (!doc.contains("sweep") || !doc["sweep"].contains("search")) return false;
  json block = doc["sweep"]["search"];
  // What the schema cannot say about a range, said with its pointer.
  for (auto it = block["parameters"].begin(); it != block["parameters"].end(); ++it) {
    const json& p = it.value();
    if (p.contains("choices")) continue;
    const std::string where = manifest.file + ":" + dotted_pointer(it.key()) + ": ";
    const double low = p["low"].get<double>(), high = p["high"].get<double>();
    if (!(low < high)) throw UserError(where + "low must be below high");
    if (p.value("log", false) && low <= 0) throw UserError(where + "a log range needs low > 0");
    if (p.value("log", false) && p.contains("step"))
      throw UserError(where + "step and log exclude each other");
    if (p["type"] == "int" && (std::floor(low) != low || std::floor(high) != high))
      throw UserError(where + "an int range needs whole low and high");
  }
  SearchSpec s;
  s.study = block.value("study", doc.value("name", std::string("study")));
  const fs::path out = fs::absolute(out_dir);
  std::string storage = block.value("storage", std::string());
  if (storage.empty()) storage = (out / "search" / (s.study + ".journal")).string();
  if (storage.find("://") == std::string::npos) {
    // A relative journal path is the manifest's, like every other path in it.
    fs::path p = storage;
    if (p.is_relative()) p = fs::path(manifest.directory) / p;
    storage = fs::absolute(p).lexically_normal().string();
    s.lock = storage + ".priorlab-lock";  // not ".lock": Optuna's own open lock is that
  } else {
    s.lock = (out / "search" / (s.study + ".priorlab-lock")).string();
  }
  s.storage = storage;
  const json& objective = block.value("objective", json::object());
  s.metric = objective.value("metric", std::string("test_success"));
  s.window = objective.value("window", 20);
  s.trials = block.value("trials", 20);
  block["study"] = s.study;
  block["storage"] = s.storage;
  block["lock"] = s.lock;
  block["trials"] = s.trials;
  if (!block.contains("direction")) block["direction"] = "maximize";
  json sampler = block.value("sampler", json::object());
  if (!sampler.contains("name")) sampler["name"] = "tpe";
  if (!sampler.contains("seed")) sampler["seed"] = doc.value("seed", 0);
  block["sampler"] = sampler;
  s.snapshot = (out / "search" / (s.study + ".json")).string();
  if (block.contains("pruner")) {
    json& pruner = block["pruner"];
    if (block["direction"] != "maximize")
      throw UserError(manifest.file +
                      ":/sweep/search/pruner: the pruner judges the training return, which a study "
                      "that minimizes its objective does not want high: set direction maximize or "
                      "leave the pruner out");
    if (!pruner.contains("name")) pruner["name"] = "median";
    if (!pruner.contains("warmup_steps")) pruner["warmup_steps"] = 0;
    if (!pruner.contains("startup_trials")) pruner["startup_trials"] = 5;
    if (!pruner.contains("min_trials")) pruner["min_trials"] = 1;
    s.prune_interval = pruner["interval_steps"].get<long>();
  }
  s.block = block;
  *spec = s;
  return true;
}

double best_window_mean(const std::vector<double>& values, int window) {
  if (values.empty()) return std::nan("");
  const std::size_t w = std::min<std::size_t>(static_cast<std::size_t>(std::max(window, 1)), values.size());
  double sum = 0, best = -INFINITY;
  for (std::size_t i = 0; i < values.size(); ++i) {
    sum += values[i];
    if (i >= w) sum -= values[i - w];
    if (i + 1 >= w) best = std::max(best, sum / static_cast<double>(w));
  }
  return best;
}

double last_window_mean(const std::vector<double>& values, int window) {
  if (values.empty()) return std::nan("");
  const std::size_t w = std::min<std::size_t>(static_cast<std::size_t>(std::max(window, 1)), values.size());
  double sum = 0;
  for (std::size_t i = values.size() - w; i < values.size(); ++i) sum += values[i];
  return sum / static_cast<double>(w);
}

Objective run_objective(const std::string& run_dir, const SearchSpec& spec) {
  Objective o;
  if (spec.metric == "test_success" || spec.metric == "test_return") {
    const fs::path eval = fs::path(run_dir) / "eval.json";
    if (!fs::exists(eval)) {
      o.why = eval.string() + " is missing (the objective " + spec.metric + " needs the manifest's eval)";
      return o;
    }
    const json e = read_json_file(eval.string());
    const char* key = spec.metric == "test_success" ? "success_rate" : "return_mean";
    if (!e.contains("aggregate") || !e["aggregate"].contains(key) || !e["aggregate"][key].is_number()) {
      o.why = eval.string() + ": no aggregate." + key;
      return o;
    }
    o.value = e["aggregate"][key].get<double>();
  } else {
    std::vector<double> returns;
    for (const auto& [step, r] : metrics_points(run_dir, false)) returns.push_back(r);
    if (returns.empty()) {
      o.why = run_dir + "/metrics.csv has no finished training episode";
      return o;
    }
    o.value = spec.metric == "best_training_return" ? best_window_mean(returns, spec.window)
                                                    : last_window_mean(returns, spec.window);
  }
  o.ok = std::isfinite(o.value);
  if (!o.ok) o.why = "the objective is not a finite number";
  return o;
}

std::vector<std::pair<long, double>> training_curve(
    const std::vector<std::vector<std::pair<double, double>>>& runs, const std::vector<long>& reachable,
    long interval, int window) {
  std::vector<std::pair<long, double>> curve;
  if (runs.empty() || interval <= 0) return curve;
  const long last = *std::min_element(reachable.begin(), reachable.end());
  for (long step = interval; step <= last; step += interval) {
    double sum = 0;
    bool every_run = true;
    for (const auto& points : runs) {
      std::vector<double> returns;
      for (const auto& [end, r] : points)
        if (end <= static_cast<double>(step)) returns.push_back(r);
      if (returns.empty()) {
        every_run = false;
        break;
      }
      sum += last_window_mean(returns, window);
    }
    if (every_run) curve.emplace_back(step, sum / static_cast<double>(runs.size()));
  }
  return curve;
}

std::string search_python() {
  if (const char* p = std::getenv("PRIORLAB_PYTHON"); p && *p) return p;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

json optuna_bridge(const std::string& command, const json& request) {
  const std::string python = search_python();
  ProcessResult r =
      run_process({python, "-c", optuna_bridge_text(), command, request.dump()}, {StderrTo::capture, ""});
  if (r.exit_code == -1) throw UserError("sweep.search needs Python with Optuna: " + r.failure);
  if (!r.ok()) {
    std::string why = one_line(r.err.empty() ? "exit code " + std::to_string(r.exit_code) : r.err, 600);
    while (!why.empty() && why.back() == ' ') why.pop_back();
    throw UserError("Optuna (" + python + "): " + why);
  }
  try {
    return json::parse(r.out);
  } catch (const json::parse_error&) {
    throw UserError("Optuna bridge: not JSON: " + one_line(r.out));
  }
}

json search_summary(const SearchSpec& spec) {
  json summary = optuna_bridge("summary", {{"search", spec.block}});
  summary["storage"] = spec.storage;
  summary["metric"] = spec.metric;
  summary["size"] = spec.trials;
  fs::create_directories(fs::path(spec.snapshot).parent_path());
  write_text_file(spec.snapshot, summary.dump(2) + "\n");
  return summary;
}

int run_search(const Manifest& base, const ManifestLoader& load, const std::string& out_dir,
               const std::string& ledger_dir, RunOptions options) {
  SearchSpec spec;
  const Plan base_plan = make_plan(base, out_dir, ledger_dir);
  if (!search_spec(base, base_plan.out_dir, &spec)) throw std::logic_error("run_search without sweep.search");
  if (options.backend != "local")
    throw UserError(
        "sweep.search runs its trials here: with Slurm, start `priorlab run` in each task of a job "
        "array, every task a worker of the same study (docs/manifests.md, \"Adaptive search\")");
  // The output folder is this worker's for the whole search (another worker of the study has its
  // own folder and the same storage), taken before any trial is asked for.
  fs::create_directories(base_plan.out_dir);
  auto lock = FolderLock::acquire(base_plan.out_dir, ".priorlab-run.lock",
                                  "priorlab run " + fs::path(base.file).filename().string());
  options.holds_folder_lock = true;
  if (spec.storage.find("://") == std::string::npos)
    fs::create_directories(fs::path(spec.storage).parent_path());
  fs::create_directories(fs::path(spec.lock).parent_path());
  const std::size_t runs_per_trial = std::max<std::size_t>(base.runs.size(), 1);
  const int cores = options.cores > 0 ? options.cores : static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN));
  const int jobs =
      options.jobs > 0 ? options.jobs : default_jobs(std::max<std::size_t>(runs_per_trial, 2), cores);
  options.jobs = jobs;
  const int per_step = std::max(1, jobs / static_cast<int>(runs_per_trial));
  const json own_list = base.document["sweep"].value("list", json::array());
  const json worker = worker_identity();
  // The settings at their lower bounds (first choices) must make a valid manifest: a path that
  // names nothing is the search block's mistake, said before any trial is asked for.
  json probe = json::object();
  for (auto it = spec.block["parameters"].begin(); it != spec.block["parameters"].end(); ++it)
    probe[it.key()] = it.value().contains("choices") ? it.value()["choices"][0] : it.value()["low"];
  {
    Manifest check;
    if (!load({"sweep.list=" + trial_list(probe, own_list).dump()}, &check))
      throw UserError(base.file +
                      ":/sweep/search/parameters: the settings at their lower bounds do not make a "
                      "valid manifest (above)");
  }
  install_stop_handlers();
  std::printf("search: study '%s' in %s, %d trial(s), %d at a time\n", spec.study.c_str(),
              spec.storage.c_str(), spec.trials, per_step);
  std::fflush(stdout);

  json tells = json::array();
  // One step with Optuna: the tells, then `count` new trials. A trial told complete whose whole
  // curve the pruner stops is told pruned instead (its runs had finished before the watcher saw).
  auto step = [&](int count) {
    json answer = optuna_bridge(
        "step", {{"search", spec.block}, {"worker", worker}, {"count", count}, {"tells", tells}});
    std::set<int> told_complete;
    for (const auto& t : tells)
      if (t["state"] == "complete") told_complete.insert(t["number"].get<int>());
    for (const auto& t : answer.value("told", json::array()))
      if (t.value("state", std::string()) == "pruned" && told_complete.count(t["number"].get<int>()))
        std::printf("search: trial %d pruned at step %ld by its whole curve (its runs finished first)\n",
                    t["number"].get<int>(), t["pruned_at"].get<long>());
    tells = json::array();
    return answer;
  };
  bool any_failed = false;
  int exit_code = 0;
  while (true) {
    const bool stopping = stop_level() > 0;
    json answer = step(stopping ? 0 : per_step);
    if (stopping) {
      exit_code = kStageInterrupted;
      break;
    }
    const json& trials = answer["trials"];
    if (trials.empty()) break;
    // Each trial loaded alone first, so that settings a component refuses fail that trial only.
    json list = json::array();
    std::vector<json> running;
    for (const auto& t : trials) {
      const json params = t["params"];
      Manifest check;
      if (!load({"sweep.list=" + trial_list(params, own_list).dump()}, &check)) {
        std::fprintf(stderr, "search: trial %d failed: its settings are not valid (above)\n",
                     t["number"].get<int>());
        tells.push_back({{"number", t["number"]},
                         {"state", "fail"},
                         {"attrs", {{"priorlab_failure", "its settings are not valid for the manifest"}}}});
        any_failed = true;
        continue;
      }
      for (const auto& e : trial_list(params, own_list)) list.push_back(e);
      running.push_back(t);
      std::printf("search: trial %d%s: %s\n", t["number"].get<int>(),
                  t.value("reclaimed", false) ? " (resumed from a killed worker)" : "",
                  params.dump().c_str());
    }
    if (running.empty()) continue;
    std::fflush(stdout);
    Manifest m;
    if (!load({"sweep.list=" + list.dump()}, &m)) return 2;
    Plan plan = make_plan(m, out_dir, ledger_dir);
    std::vector<TrialRuns> of_trial;
    for (const auto& t : running) of_trial.push_back(trial_runs(plan, t["params"]));
    // The pruner's watch: a trial's curve goes to Optuna when it has a step more than last time,
    // and a trial the median pruner stops has its runs stopped (and not started).
    std::map<int, long> pruned_at;  // trial number -> step
    std::vector<std::size_t> reported(running.size(), 0);
    RunOptions step_options = options;
    if (spec.prune_interval > 0)
      step_options.watch = [&](const std::vector<int>& now) {
        std::vector<int> stop;
        const std::set<int> live(now.begin(), now.end());
        for (std::size_t j = 0; j < running.size(); ++j) {
          const int number = running[j]["number"].get<int>();
          if (pruned_at.count(number)) continue;
          bool active = false;
          for (int k : of_trial[j].train_stages) active |= live.count(k) > 0;
          if (!active) continue;
          const json curve = trial_curve(plan, of_trial[j], spec, live);
          if (curve.size() <= reported[j]) continue;
          reported[j] = curve.size();
          const json answer =
              optuna_bridge("report", {{"search", spec.block}, {"number", number}, {"curve", curve}});
          if (!answer["pruned_at"].is_number()) continue;
          pruned_at[number] = answer["pruned_at"].get<long>();
          std::printf("search: trial %d pruned at step %ld\n", number, pruned_at[number]);
          std::fflush(stdout);
          stop.insert(stop.end(), of_trial[j].stages.begin(), of_trial[j].stages.end());
        }
        return stop;
      };
    const int rc = run_plan(plan, m, step_options);
    refresh_states(plan);
    for (std::size_t j = 0; j < running.size(); ++j) {
      const json& t = running[j];
      const int number = t["number"].get<int>();
      const json curve = spec.prune_interval > 0 ? trial_curve(plan, of_trial[j], spec, {}) : json::array();
      json folders = json::array();
      for (int r : of_trial[j].runs) folders.push_back(fs::relative(plan.run_dirs[r], plan.out_dir).string());
      if (pruned_at.count(number)) {
        mark_pruned(plan, of_trial[j], spec, number, pruned_at[number]);
        tells.push_back({{"number", number},
                         {"state", "pruned"},
                         {"curve", curve},
                         {"attrs", {{"priorlab_runs", folders}}}});
        continue;
      }
      std::vector<double> values;
      json per_run = json::array();
      std::string failure;
      bool unfinished = false;
      for (int i : of_trial[j].runs) {
        if (const Stage* stage = unfinished_stage(plan, i)) {
          if (rc == kStageInterrupted) {
            unfinished = true;
          } else if (failure.empty()) {
            failure = stage_failure(*stage);
          }
          continue;
        }
        Objective o = run_objective(plan.run_dirs[i], spec);
        if (!o.ok) {
          if (failure.empty()) failure = o.why;
          continue;
        }
        values.push_back(o.value);
        per_run.push_back(o.value);
      }
      if (unfinished && failure.empty()) continue;  // interrupted: RUNNING until a rerun resumes it
      if (!failure.empty() || values.empty()) {
        if (failure.empty()) failure = "no run of the trial was found in the plan";
        std::fprintf(stderr, "search: trial %d failed: %s\n", number, one_line(failure, 400).c_str());
        tells.push_back(
            {{"number", number},
             {"state", "fail"},
             {"attrs", {{"priorlab_runs", folders}, {"priorlab_failure", one_line(failure, 400)}}}});
        any_failed = true;
        continue;
      }
      double mean = 0;
      for (double v : values) mean += v;
      mean /= static_cast<double>(values.size());
      std::printf("search: trial %d: %s = %.6g\n", number, spec.metric.c_str(), mean);
      tells.push_back({{"number", number},
                       {"state", "complete"},
                       {"value", mean},
                       {"curve", curve},
                       {"attrs", {{"priorlab_runs", folders}, {"priorlab_values", per_run}}}});
    }
    std::fflush(stdout);
    if (rc == kStageInterrupted) {  // the finished trials are told below
      exit_code = kStageInterrupted;
      break;
    }
  }
  if (!tells.empty()) step(0);
  const json summary = search_summary(spec);
  if (summary.contains("best") && summary["best"].is_object())
    std::printf("search: best trial %d: %s = %.6g with %s\n", summary["best"]["number"].get<int>(),
                spec.metric.c_str(), summary["best"]["value"].get<double>(),
                summary["best"]["params"].dump().c_str());
  std::printf("search: %s\n", spec.snapshot.c_str());
  if (exit_code != 0) return exit_code;
  return any_failed ? 1 : 0;
}

std::vector<json> search_snapshots(const std::string& out_dir) {
  std::vector<json> out;
  const fs::path dir = fs::path(out_dir) / "search";
  if (!fs::is_directory(dir)) return out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    try {
      json s = read_json_file(f.string());
      if (s.is_object() && s.contains("trials")) out.push_back(s);
    } catch (const std::exception&) {
    }
  }
  return out;
}

std::string render_search(const json& s, const std::string& plots_dir, std::vector<std::string>* written) {
  std::ostringstream md;
  const std::string study = s.value("study", std::string("study"));
  md << "## Search: study " << study << "\n\n";
  const json& trials = s["trials"];
  std::map<std::string, int> states;
  for (const auto& t : trials) ++states[t.value("state", std::string("?"))];
  md << trials.size() << " of " << s.value("size", 0) << " trial(s)";
  for (const auto& [state, n] : states) md << ", " << n << " " << state;
  md << "; objective " << s.value("metric", std::string("?")) << " ("
     << s.value("direction", std::string("?")) << "), storage " << s.value("storage", std::string("?"))
     << "\n\n";
  std::vector<const json*> done;
  for (const auto& t : trials)
    if (t.value("state", std::string()) == "complete" && t["value"].is_number()) done.push_back(&t);
  const bool maximize = s.value("direction", std::string("maximize")) == "maximize";
  std::sort(done.begin(), done.end(), [&](const json* a, const json* b) {
    const double x = (*a)["value"].get<double>(), y = (*b)["value"].get<double>();
    return maximize ? x > y : x < y;
  });
  if (!done.empty()) {
    md << "| rank | trial | objective | settings | runs |\n|---:|---:|---:|---|---|\n";
    for (std::size_t i = 0; i < std::min<std::size_t>(done.size(), 5); ++i) {
      const json& t = *done[i];
      std::string runs;
      for (const auto& r : t.value("runs", json::array()))
        runs += (runs.empty() ? "" : ", ") + r.get<std::string>();
      md << "| " << i + 1 << " | " << t["number"].get<int>() << " | " << t["value"].get<double>() << " | "
         << one_line(t["params"].dump(), 400) << " | " << runs << " |\n";
    }
    md << "\n";
  }
  for (const auto& t : trials)
    if (t.value("state", std::string()) == "fail")
      md << "- trial " << t["number"].get<int>() << " failed: "
         << one_line(t.value("why", json()).is_string() ? t["why"].get<std::string>()
                                                        : std::string("no reason recorded"),
                     400)
         << "\n";
  for (const auto& t : trials)
    if (t.value("state", std::string()) == "pruned")
      md << "- trial " << t["number"].get<int>() << " pruned at step "
         << (t.value("pruned_at", json()).is_number() ? std::to_string(t["pruned_at"].get<long>())
                                                      : std::string("?"))
         << (t["value"].is_number()
                 ? " (training return there " + short_number(t["value"].get<double>()) + ")"
                 : std::string())
         << ": " << one_line(t["params"].dump(), 300) << "\n";
  const json& importance = s.value("importance", json::object());
  if (!importance.empty()) {
    md << "\nParameter importance (Optuna's fANOVA):\n\n| parameter | importance |\n|---|---:|\n";
    for (auto it = importance.begin(); it != importance.end(); ++it)
      md << "| " << it.key() << " | " << it.value().get<double>() << " |\n";
  } else if (s.contains("importance_note") && !s["importance_note"].get<std::string>().empty()) {
    md << "\nParameter importance: not computed (" << one_line(s["importance_note"].get<std::string>(), 300)
       << ")\n";
  }
  if (!plots_dir.empty() && !done.empty()) {
    fs::create_directories(plots_dir);
    const std::string base = (fs::path(plots_dir) / ("search_" + study)).string();
    std::ofstream dat(base + ".dat");
    std::vector<const json*> by_number(done.begin(), done.end());
    std::sort(by_number.begin(), by_number.end(), [](const json* a, const json* b) {
      return (*a)["number"].get<int>() < (*b)["number"].get<int>();
    });
    double best = maximize ? -INFINITY : INFINITY;
    for (const json* t : by_number) {
      const double v = (*t)["value"].get<double>();
      best = maximize ? std::max(best, v) : std::min(best, v);
      dat << (*t)["number"].get<int>() << " " << v << " " << best << "\n";
    }
    dat.close();
    std::ofstream gp(base + ".gp");
    gp << "set terminal pngcairo size 800,500\nset output " << gp_path(base + ".png") << "\n"
       << "set title " << gp_quote("study " + study + ": objective over trials") << "\n"
       << "set xlabel 'trial'\nset ylabel " << gp_quote(s.value("metric", std::string("objective"))) << "\n"
       << "set key below\nset grid\n"
       << "plot " << gp_path(base + ".dat")
       << " using 1:2 with points pt 7 title 'each trial', '' using 1:3 with steps lw 2 "
       << "title 'best so far'\n"
       << "set terminal svg size 800,500\nset output " << gp_path(base + ".svg") << "\nreplot\n";
    gp.close();
    run_gnuplot(base + ".gp", base);
    written->push_back(base + ".png");
    md << "\n![objective over trials](" << base << ".png)\n";
  }
  return md.str();
}

}  // namespace priorlab
