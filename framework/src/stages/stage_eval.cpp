// The eval stage: the trained agent on the evaluation flows with its deterministic action
// (paper Sec. V-B: 50 test episodes), writing eval.json with outcomes and vehicle dynamics.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "priorlab/episode.h"
#include "records/checksums.h"
#include "records/records.h"
#include "stages/episodes.h"
#include "stages/frames.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {

// eval.policy: "final" (the last checkpoint) or "best" (the best training return, the paper's
// protocol), loaded into the agent. A run too short to have a best (at most 20 episodes) is
// tested with its final policy, and eval.json says so. Returns the policy tested and its
// step and episode.
std::pair<std::string, json> load_tested_policy(StageRun& stage, Agent& agent, std::string policy) {
  const fs::path dir = stage.dir;
  json policy_info;
  if (policy == "best" && fs::exists(dir / "best" / "best.json")) {
    verify_checksums((dir / "best").string(), "best policy");
    policy_info = read_json_file((dir / "best" / "best.json").string());
    agent.load_policy((dir / "best" / "agent").string());
  } else {
    if (policy == "best")
      stage.log.write(LogLevel::warning, "eval",
                      "no best policy (fewer than 21 training episodes): testing the final one");
    policy = "final";
    verify_checksums((dir / "checkpoint").string(), "checkpoint");
    agent.load((dir / "checkpoint" / "agent").string());
    json state = read_json_file((dir / "checkpoint" / "state.json").string());
    policy_info = {{"step", state.value("step", 0L)}, {"episode", state.value("episode", 0L)}};
  }
  return {policy, policy_info};
}

}  // namespace

int run_eval_stage(StageRun& stage) {
  const json& eval = stage.run["eval"];
  const int episodes = eval["episodes"].get<int>();
  const Split split = eval.at("split").get<std::string>() == "train" ? Split::train : Split::test;
  const bool deterministic = eval.at("deterministic").get<bool>();
  const bool record = eval.at("record_dynamics").get<bool>();
  int videos = eval.value("videos", 0);
  const std::uint64_t seed = stage.run.at("seed").get<std::uint64_t>();

  auto env = stage.registry.create_as<Environment>(ComponentKind::environment, stage.run["env"],
                                                   stage.context(seeds::eval_env));
  const EnvSpec& spec = env->spec();
  auto agent = stage.make_agent(spec);
  if (!fs::exists(fs::path(stage.dir) / "checkpoint" / "agent"))
    throw UserError(stage.dir + ": no trained agent to evaluate (checkpoint/agent)");
  const auto [policy, policy_info] = load_tested_policy(stage, *agent, eval.at("policy").get<std::string>());

  if (videos > 0 && !has_agent_view(spec)) {
    stage.log.write(
        LogLevel::warning, "eval",
        "eval.videos: the observations of '" + spec.name + "' are not images; no videos recorded");
    videos = 0;
  }
  const int flows = split == Split::test ? spec.test_flows : spec.train_flows;
  EpisodeDriver driver(*env);
  AgentPolicy policy_acting(*agent, deterministic ? ActMode::deterministic : ActMode::explore);
  DynamicsRecorder dynamics;
  EpisodeLimits limits;
  limits.stop = [] { return stop_level() >= 1; };
  json results = json::array();
  ProgressFile progress(stage.dir, "eval", episodes);
  for (int i = 0; i < episodes; ++i) {
    int flow = flows > 0 ? i % flows : -1;
    std::uint64_t episode_seed = seeds::eval_episode(seed, i);
    std::vector<EpisodeObserver*> observers;
    if (record) observers.push_back(&dynamics);
    std::unique_ptr<FrameWriter> video;
    char video_name[64];
    std::snprintf(video_name, sizeof video_name, "videos/episode_%02d_flow_%02d.mp4", i, flow);
    if (i < videos) {
      fs::create_directories(fs::path(stage.dir) / "videos");
      FrameOptions o;
      o.video_file = (fs::path(stage.dir) / video_name).string();
      o.env_name = spec.name;
      video = std::make_unique<FrameWriter>(o, spec);
      observers.push_back(video.get());
    }
    EpisodeEnd end = driver.run(policy_acting, {episode_seed, split, flow}, observers, limits);
    if (!end.done()) return kStageInterrupted;
    json e = episode_record(i, flow, episode_seed, end, spec);
    if (record && !dynamics.series().empty()) e["dynamics"] = dynamics.series();
    if (video) e["video"] = video_name;
    results.push_back(e);
    progress.update(i + 1, {{"successes", summarise_episodes(results)["successes"]}});
  }
  json out = {{"key", stage.spec["key"]},
              {"split", to_string(split)},
              {"deterministic", deterministic},
              {"method", stage.run.value("method", "")},
              {"task", stage.run.value("task", "")},
              {"seed", seed},
              {"step_seconds", spec.step_seconds},
              {"policy", policy},
              {"policy_step", policy_info.value("step", 0L)},
              {"policy_episode", policy_info.value("episode", 0L)},
              {"aggregate", summarise_episodes(results)},
              {"episodes", results}};
  write_json_file((fs::path(stage.dir) / "eval.json").string(), out, -1);
  env->close();
  write_checksums(stage.dir, seal_paths(stage.dir, "eval"), seal_file("eval"));
  return kStageOk;
}

}  // namespace priorlab
