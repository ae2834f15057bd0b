#include "experiment/plan.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>

#include "core/kernels.h"
#include "records/checksums.h"
#include "records/ledger.h"
#include "records/records.h"

namespace priorlab {
namespace fs = std::filesystem;

const char* to_string(StageKind kind) {
  switch (kind) {
    case StageKind::demos:
      return "demos";
    case StageKind::prior:
      return "prior";
    case StageKind::train:
      return "train";
    case StageKind::eval:
      return "eval";
  }
  return "unknown";
}

bool parse_stage_kind(const std::string& text, StageKind* kind) {
  for (StageKind k : {StageKind::demos, StageKind::prior, StageKind::train, StageKind::eval})
    if (text == to_string(k)) {
      *kind = k;
      return true;
    }
  return false;
}

const char* to_string(StageState state) {
  switch (state) {
    case StageState::todo:
      return "todo";
    case StageState::partial:
      return "partial";
    case StageState::cached:
      return "cached";
    case StageState::recorded:
      return "recorded";
  }
  return "unknown";
}

std::string run_folder_name(const RunSpec& run, const std::string& train_key) {
  std::string label;
  for (char c : run.label) {
    bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '=' || c == ',' || c == '.' || c == '_' ||
              c == '-';
    label += ok ? c : '_';
  }
  if (label.size() > 120) label = label.substr(0, 120);
  return (label.empty() ? "run" : label) + "-" + train_key.substr(0, 16);
}

json eval_stage_config(const json& run_config, const std::string& train_key, bool seeded) {
  // Videos are pictures of the same episodes: they change no number, so not the key either.
  json eval_settings = run_config.at("eval");
  eval_settings.erase("videos");
  json config = {{"eval", eval_settings}, {"train_key", train_key}};
  // The seed draws the test episodes (seeds::eval_episode) and the evaluation's traffic: a seeded
  // run's train key holds it already, an unseeded run's does not.
  if (!seeded) config["seed"] = run_config.at("seed");
  return config;
}

namespace {

int add_stage(Plan& plan, std::map<std::string, int>& by_key, Stage stage, int run,
              const std::string& folder = "") {
  std::string id = std::string(to_string(stage.kind)) + stage.key + (folder.empty() ? "" : " " + folder);
  auto it = by_key.find(id);
  if (it != by_key.end()) {
    plan.stages[it->second].runs.push_back(run);
    return it->second;
  }
  stage.runs.push_back(run);
  plan.stages.push_back(stage);
  by_key[id] = static_cast<int>(plan.stages.size()) - 1;
  return by_key[id];
}

// The output folder (--out, else the manifest's out_dir, which manifests that share stages name
// alike, else runs/<name>; relative to the working directory) and the ledger (--ledger, else
// the manifest's, relative to it; "none": no ledger).
void place_plan(Plan& plan, const Manifest& manifest, const std::string& out_dir_in,
                const std::string& ledger_in) {
  fs::path out = out_dir_in;
  if (out.empty()) out = manifest.document.value("out_dir", std::string());
  if (out.empty()) out = fs::path("runs") / plan.name;
  plan.out_dir = fs::absolute(out).lexically_normal().string();
  fs::path ledger = ledger_in;
  if (ledger.empty()) {
    std::string named = manifest.document.value("ledger", std::string());
    if (!named.empty()) ledger = fs::path(manifest.directory) / named;
  }
  if (!ledger.empty() && ledger != "none") plan.ledger_dir = fs::absolute(ledger).lexically_normal().string();
}

// One run's stages (demos, prior, train, eval), each keyed by what changes its bits and shared
// with any earlier run that has the same key.
void add_run_stages(Plan& plan, std::map<std::string, int>& by_key, const RunSpec& spec, int run) {
  const json& c = spec.config;
  int demos = -1, prior = -1;
  // The kernels and the encoder backend change a prior's and a training's bits (not the
  // demonstrations', which are the demonstrator's driving): in their keys, where not the default.
  const json compute = compute_key_fields(compute_settings_of(c));
  json train_inputs = json::object();
  if (c.contains("demos")) {
    Stage s;
    s.kind = StageKind::demos;
    s.config = {{"env", c["env"]}, {"demos", c["demos"]}};
    s.key = stable_hash(s.config);
    s.dir = (fs::path(plan.out_dir) / "stages" / ("demos-" + s.key)).string();
    demos = add_stage(plan, by_key, s, run);
    train_inputs["demos"] = plan.stages[demos].key;
  }
  if (c.contains("prior") && demos >= 0) {
    Stage s;
    s.kind = StageKind::prior;
    // Not the run seed: a seed sweep shares one prior (its own seed is in its config).
    s.config = {{"prior", c["prior"]}, {"env", c["env"]}, {"device", c["device"]}};
    s.config["demos_key"] = plan.stages[demos].key;
    s.config.update(compute);
    s.key = stable_hash(s.config);
    s.dir = (fs::path(plan.out_dir) / "stages" / ("prior-" + s.key)).string();
    s.inputs = {demos};
    prior = add_stage(plan, by_key, s, run);
    train_inputs["prior"] = plan.stages[prior].key;
  }
  Stage train;
  train.kind = StageKind::train;
  // An unseeded run (BC on the prior's mean) is the same run for every seed of a sweep.
  train.config = {{"env", c["env"]},
                  {"train", c["train"]},
                  {"seed", spec.seeded ? c["seed"] : json(nullptr)},
                  {"device", c["device"]},
                  {"inputs", train_inputs}};
  train.config.update(compute);
  train.key = stable_hash(train.config);
  std::string run_dir = (fs::path(plan.out_dir) / "runs" / run_folder_name(spec, train.key)).string();
  train.dir = run_dir;
  if (demos >= 0) train.inputs.push_back(demos);
  if (prior >= 0) train.inputs.push_back(prior);
  // An unseeded training (BC: the prior's mean) is one policy for every seed of a sweep, but
  // each seed's run draws its own test episodes into its own folder: one train stage per run
  // folder, with the same key (the same bits), and eval keys that differ by the seed.
  int t = add_stage(plan, by_key, train, run, spec.seeded ? std::string() : run_dir);
  plan.run_dirs.push_back(plan.stages[t].dir);
  if (c["eval"].value("episodes", 0) > 0) {
    Stage eval;
    eval.kind = StageKind::eval;
    eval.config = eval_stage_config(c, plan.stages[t].key, spec.seeded);
    eval.key = stable_hash(eval.config);
    eval.dir = plan.stages[t].dir;
    // The agent is rebuilt for evaluation: it needs the train stage and what the train stage read.
    eval.inputs = {t};
    for (int in : plan.stages[t].inputs) eval.inputs.push_back(in);
    add_stage(plan, by_key, eval, run);
  }
}

}  // namespace

Plan make_plan(const Manifest& manifest, const std::string& out_dir_in, const std::string& ledger_in) {
  Plan plan;
  plan.manifest = manifest.file;
  plan.name = manifest.document.value("name", std::string("experiment"));
  place_plan(plan, manifest, out_dir_in, ledger_in);
  require_current_ledger(plan.ledger_dir);
  plan.runs = manifest.runs;
  std::map<std::string, int> by_key;
  for (std::size_t r = 0; r < manifest.runs.size(); ++r)
    add_run_stages(plan, by_key, manifest.runs[r], static_cast<int>(r));
  refresh_states(plan);
  return plan;
}

json merge_plan_documents(const json& earlier, const json& latest) {
  json out = latest;
  if (!earlier.is_object()) return out;
  std::map<std::string, int> stage_at, run_at;  // dir -> index in out
  for (std::size_t i = 0; i < out["stages"].size(); ++i)
    stage_at[out["stages"][i].value("dir", "")] = static_cast<int>(i);
  for (std::size_t i = 0; i < out["runs"].size(); ++i)
    run_at[out["runs"][i].value("dir", "")] = static_cast<int>(i);
  const json old_stages = earlier.value("stages", json::array()),
             old_runs = earlier.value("runs", json::array());
  // Index maps from the earlier document's numbering to the merged one's: a stage or run the
  // latest plan has too is the latest's; the others are appended.
  std::vector<int> stage_map(old_stages.size()), run_map(old_runs.size());
  std::vector<bool> appended_stage(old_stages.size()), appended_run(old_runs.size());
  int next = static_cast<int>(out["stages"].size());  // appended stages: consecutive, in their earlier order
  for (std::size_t i = 0; i < old_stages.size(); ++i) {
    auto it = stage_at.find(old_stages[i].value("dir", ""));
    appended_stage[i] = it == stage_at.end();
    stage_map[i] = appended_stage[i] ? next++ : it->second;
  }
  int next_run = static_cast<int>(out["runs"].size());
  for (std::size_t i = 0; i < old_runs.size(); ++i) {
    auto it = run_at.find(old_runs[i].value("dir", ""));
    appended_run[i] = it == run_at.end();
    run_map[i] = appended_run[i] ? next_run++ : it->second;
  }
  auto remap = [](const json& indices, const std::vector<int>& map) {
    json r = json::array();
    for (const auto& i : indices)
      if (i.is_number_integer() && i.get<std::size_t>() < map.size()) r.push_back(map[i.get<std::size_t>()]);
    return r;
  };
  for (std::size_t i = 0; i < old_stages.size(); ++i) {
    if (!appended_stage[i]) continue;
    json st = old_stages[i];
    st["inputs"] = remap(st.value("inputs", json::array()), stage_map);
    json users = json::array();
    for (const auto& u : st.value("runs", json::array()))
      if (u.is_number_integer() && u.get<std::size_t>() < old_runs.size() &&
          appended_run[u.get<std::size_t>()])
        users.push_back(run_map[u.get<std::size_t>()]);
    st["runs"] = users;
    out["stages"].push_back(st);
  }
  for (std::size_t i = 0; i < old_runs.size(); ++i) {
    if (!appended_run[i]) continue;
    json run = old_runs[i];
    run["index"] = run_map[i];
    run["stages"] = remap(run.value("stages", json::array()), stage_map);
    // A stage the latest plan shares with this earlier run lists it among its users too.
    for (const auto& st : run["stages"]) {
      json& users = out["stages"][st.get<std::size_t>()]["runs"];
      if (std::find(users.begin(), users.end(), json(run_map[i])) == users.end()) users.push_back(run_map[i]);
    }
    out["runs"].push_back(run);
  }
  return out;
}

void write_plan(const Plan& plan) {
  fs::path out = plan.out_dir;
  fs::create_directories(out / "plans");
  json doc = plan.to_json();
  write_json_file((out / "plan.json").string(), doc);
  std::string name;
  for (char c : plan.name)
    name += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') ? c : '_';
  // The manifest's plan in this folder is the union of its runs so far: runners of disjoint parts
  // of one sweep (--set sweep.grid.seed=[1], one method each) into one folder all stay listed,
  // so that report OUT and ledger add OUT see every run of the manifest, not the last runner's.
  const fs::path kept = out / "plans" / ((name.empty() ? "experiment" : name) + ".json");
  json earlier;
  std::error_code ec;
  if (fs::exists(kept, ec)) {
    try {
      earlier = read_json_file(kept.string());
    } catch (const std::exception&) {
      earlier = json();  // unreadable: the latest plan alone, as before
    }
  }
  write_json_file(kept.string(), merge_plan_documents(earlier, doc));
}

std::vector<std::string> plan_files(const std::string& out_dir) {
  std::vector<std::string> plans;
  std::error_code ec;
  fs::path out = out_dir;
  if (fs::is_directory(out / "plans", ec)) {
    for (const auto& e : fs::directory_iterator(out / "plans"))
      if (e.path().extension() == ".json") plans.push_back(e.path().string());
    std::sort(plans.begin(), plans.end());
  } else if (fs::exists(out / "plan.json", ec)) {
    plans.push_back((out / "plan.json").string());
  }
  return plans;
}

bool stage_finished(const Stage& stage) {
  return stage_status_complete(read_stage_status(stage.dir, to_string(stage.kind)), stage.key);
}

void refresh_states(Plan& plan) {
  for (auto& s : plan.stages) {
    if (stage_finished(s)) {
      s.state = StageState::cached;
      // A finished stage's sealed files are what it wrote, or the plan refuses naming the file.
      if (s.kind == StageKind::train || s.kind == StageKind::eval)
        verify_stage_seal(s.dir, to_string(s.kind));
    } else if (s.kind == StageKind::train && has_checkpoint(s.dir)) {
      s.state = StageState::partial;
    } else {
      s.state = StageState::todo;
    }
  }
  if (plan.ledger_dir.empty()) return;
  // Readers come after their inputs: walk backwards so that a stage sees its readers' states.
  auto done = [](const Stage& s) { return s.state == StageState::cached || s.state == StageState::recorded; };
  for (std::size_t i = plan.stages.size(); i-- > 0;) {
    Stage& s = plan.stages[i];
    if (s.state == StageState::cached) continue;
    bool all_readers_done = true, a_reader_recorded = false;
    for (std::size_t j = i + 1; j < plan.stages.size(); ++j) {
      const auto& in = plan.stages[j].inputs;
      if (std::find(in.begin(), in.end(), static_cast<int>(i)) == in.end()) continue;
      all_readers_done = all_readers_done && done(plan.stages[j]);
      a_reader_recorded = a_reader_recorded || plan.stages[j].state == StageState::recorded;
    }
    switch (s.kind) {
      case StageKind::eval:
        if (!ledger_stage_record(plan.ledger_dir, s).is_null()) s.state = StageState::recorded;
        break;
      case StageKind::train:
        // Its policy is not in the ledger: an eval still to run needs the stage itself.
        if (all_readers_done && !ledger_stage_record(plan.ledger_dir, s).is_null())
          s.state = StageState::recorded;
        break;
      case StageKind::demos:
      case StageKind::prior:
        if (all_readers_done && a_reader_recorded) s.state = StageState::recorded;
        break;
    }
  }
  // A prior the ledger carries (its files beside its record) is read from there by the stages
  // still to run, instead of being fitted again: on a machine of another kernel class a refit
  // would differ in the last bits and every run on it be refused. Demonstrations are the
  // demonstrator's driving and regenerate bit for bit anywhere: they are not carried.
  for (auto& s : plan.stages) {
    if (s.kind != StageKind::prior || s.state == StageState::cached || s.state == StageState::recorded)
      continue;
    const std::string carried = ledger_carried_prior(plan.ledger_dir, s);
    if (carried.empty()) continue;
    s.dir = carried;
    s.state = StageState::recorded;
  }
}

json Plan::to_json() const {
  json out;
  out["manifest"] = manifest;
  out["name"] = name;
  out["out_dir"] = out_dir;
  out["ledger"] = ledger_dir.empty() ? json(nullptr) : json(ledger_dir);
  out["runs"] = json::array();
  for (std::size_t r = 0; r < runs.size(); ++r) {
    json run = {{"index", runs[r].index},
                {"label", runs[r].label},
                {"dir", run_dirs[r]},
                {"method", runs[r].config.value("method", "")},
                {"task", runs[r].config.value("task", "")},
                {"seed", runs[r].config.value("seed", 0)},
                {"seeded", runs[r].seeded},
                {"report", runs[r].config.value("report", json::object())},
                {"overrides", runs[r].overrides},
                {"stages", json::array()}};
    for (std::size_t i = 0; i < stages.size(); ++i)
      for (int user : stages[i].runs)
        if (user == static_cast<int>(r)) run["stages"].push_back(i);
    out["runs"].push_back(run);
  }
  out["stages"] = json::array();
  for (const auto& s : stages)
    out["stages"].push_back({{"kind", to_string(s.kind)},
                             {"key", s.key},
                             {"dir", s.dir},
                             {"state", to_string(s.state)},
                             {"inputs", s.inputs},
                             {"runs", s.runs}});
  return out;
}

}  // namespace priorlab
