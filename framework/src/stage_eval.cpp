// The eval stage: the trained agent on the evaluation flows with its deterministic action
// (paper Sec. V-B: 50 test episodes), writing eval.json with outcomes and vehicle dynamics.
#include <cmath>
#include <filesystem>
#include <map>
#include <vector>

#include "priorlab/environment.h"
#include "demos.h"
#include "records.h"
#include "stage.h"

namespace priorlab {
namespace fs = std::filesystem;

json summarise_episodes(const json& episodes) {
  std::map<std::string, int> outcomes;
  std::vector<double> durations, returns;
  int successes = 0;
  for (const auto& e : episodes) {
    outcomes[e["outcome"].get<std::string>()]++;
    returns.push_back(e["return"].get<double>());
    if (e["success"].get<bool>()) {
      ++successes;
      durations.push_back(e["duration_s"].get<double>());
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  // Sample standard deviation (n - 1), as the paper's tables report spread over episodes.
  auto sd = [&](const std::vector<double>& v) {
    if (v.size() < 2) return 0.0;
    double m = mean(v), s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  json agg;
  agg["episodes"] = episodes.size();
  agg["successes"] = successes;
  agg["success_rate"] = episodes.empty() ? 0.0 : static_cast<double>(successes) / episodes.size();
  agg["duration_mean_s"] = durations.empty() ? json(nullptr) : json(mean(durations));
  agg["duration_sd_s"] = durations.empty() ? json(nullptr) : json(sd(durations));
  agg["return_mean"] = mean(returns);
  agg["return_sd"] = sd(returns);
  agg["outcomes"] = outcomes;
  return agg;
}

int run_eval_stage(StageRun& stage) {
  const json& eval = stage.run["eval"];
  const int episodes = eval["episodes"].get<int>();
  const Split split = eval.value("split", "test") == "train" ? Split::train : Split::test;
  const bool deterministic = eval.value("deterministic", true);
  const bool record = eval.value("record_dynamics", true);
  const std::uint64_t seed = stage.run.value("seed", 0ULL);

  auto env = stage.registry.create_as<Environment>(ComponentKind::environment, stage.run["env"],
                                                   stage.context(11));
  const EnvSpec& spec = env->spec();
  auto agent = stage.make_agent(spec);
  fs::path checkpoint = fs::path(stage.dir) / "checkpoint" / "agent";
  if (!fs::exists(checkpoint)) throw UserError(stage.dir + ": no trained agent to evaluate (checkpoint/agent)");
  // eval.policy: "final" (the last checkpoint) or "best" (the best training return, the paper's
  // protocol). A run too short to have a best (at most 20 episodes) is tested with its final
  // policy, and eval.json says so.
  std::string policy = eval.value("policy", std::string("final"));
  json policy_info;
  if (policy == "best" && fs::exists(fs::path(stage.dir) / "best" / "best.json")) {
    policy_info = read_json_file((fs::path(stage.dir) / "best" / "best.json").string());
    agent->load_policy((fs::path(stage.dir) / "best" / "agent").string());
  } else {
    if (policy == "best")
      stage.log.write(LogLevel::warning, "eval", "no best policy (fewer than 21 training episodes): testing the final one");
    policy = "final";
    agent->load(checkpoint.string());
    json state = read_json_file((fs::path(stage.dir) / "checkpoint" / "state.json").string());
    policy_info = {{"step", state.value("step", 0L)}, {"episode", state.value("episode", 0L)}};
  }

  const int flows = split == Split::test ? spec.test_flows : spec.train_flows;
  std::vector<unsigned char> obs(spec.obs_bytes());
  std::vector<float> action(static_cast<std::size_t>(spec.action_dim));
  json results = json::array();
  ProgressFile progress(stage.dir, "eval", episodes);
  for (int i = 0; i < episodes; ++i) {
    int flow = flows > 0 ? i % flows : -1;
    std::uint64_t episode_seed = eval_episode_seed(seed, i);
    env->reset({episode_seed, split, flow}, obs.data());
    double ret = 0;
    long length = 0;
    StepResult r;
    std::map<std::string, std::vector<double>> series;
    do {
      agent->act(obs.data(), deterministic ? ActMode::deterministic : ActMode::explore, action.data());
      r = env->step(action.data(), obs.data());
      ret += r.reward;
      ++length;
      if (record && r.dynamics.valid) {
        series["speed"].push_back(r.dynamics.speed);
        series["accel"].push_back(r.dynamics.accel);
        series["jerk"].push_back(r.dynamics.jerk);
        series["yaw_rate"].push_back(r.dynamics.yaw_rate);
        series["curvature"].push_back(r.dynamics.curvature);
      }
    } while (!r.done() && stop_level() < 1);
    if (!r.done()) return kStageInterrupted;
    json e = {{"index", i}, {"flow", flow}, {"seed", episode_seed}, {"outcome", to_string(r.outcome)},
              {"success", r.outcome == Outcome::success}, {"return", ret}, {"length", length},
              {"duration_s", spec.step_seconds > 0 ? length * spec.step_seconds : static_cast<double>(length)}};
    if (record && !series.empty()) e["dynamics"] = series;
    results.push_back(e);
    progress.update(i + 1, {{"successes", summarise_episodes(results)["successes"]}});
  }
  json out = {{"key", stage.spec["key"]}, {"split", to_string(split)}, {"deterministic", deterministic},
              {"method", stage.run.value("method", "")}, {"task", stage.run.value("task", "")},
              {"seed", seed}, {"step_seconds", spec.step_seconds},
              {"policy", policy}, {"policy_step", policy_info.value("step", 0L)},
              {"policy_episode", policy_info.value("episode", 0L)},
              {"aggregate", summarise_episodes(results)}, {"episodes", results}};
  write_json_file((fs::path(stage.dir) / "eval.json").string(), out, -1);
  env->close();
  return kStageOk;
}

}  // namespace priorlab
