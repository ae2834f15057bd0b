#include "cli/render.h"

#include <filesystem>
#include <sstream>

#include "priorlab/agent.h"
#include "priorlab/demonstrator.h"
#include "priorlab/episode.h"
#include "records/checksums.h"
#include "stages/frames.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {

struct PrintLog : Log {
  void write(LogLevel level, const std::string& source, const std::string& message) override {
    if (level >= LogLevel::info) std::fprintf(stderr, "%s: %s\n", source.c_str(), message.c_str());
  }
};

}  // namespace

int render_episode(PluginRegistry& registry, const RenderOptions& o) {
  PrintLog log;
  Context ctx;
  ctx.seed = o.seed;
  ctx.log = &log;
  ctx.factory = &registry;
  json env_block = o.env_config;
  env_block["name"] = o.env;
  auto env = registry.create_as<Environment>(ComponentKind::environment, env_block, ctx);
  const EnvSpec& spec = env->spec();
  ctx.env_spec = &spec;

  std::shared_ptr<Demonstrator> demonstrator;
  std::shared_ptr<Agent> agent;
  std::unique_ptr<Policy> policy;
  const std::string& name = o.policy;
  if (name.rfind("demonstrator:", 0) == 0) {
    json block = o.policy_config.empty() ? json::object() : json::parse(o.policy_config);
    block["name"] = name.substr(13);
    demonstrator = registry.create_as<Demonstrator>(ComponentKind::demonstrator, block, ctx);
    policy = std::make_unique<DemonstratorPolicy>(*demonstrator);
  } else if (name.rfind("agent:", 0) == 0) {
    // The run's agent assembled as its train and eval stages assemble it (with its prior and
    // demonstrations), then its last checkpoint's policy.
    fs::path run = name.substr(6);
    fs::path spec_file = run / "stage-train.json";
    if (!fs::exists(spec_file)) throw UserError(run.string() + ": not a run folder (no stage-train.json)");
    agent = assemble_run_agent(registry, read_json_file(spec_file.string()), spec, ctx);
    verify_checksums((run / "checkpoint").string(), "checkpoint");
    agent->load((run / "checkpoint" / "agent").string());
    policy = std::make_unique<AgentPolicy>(*agent, ActMode::deterministic);
  } else if (name.rfind("constant:", 0) == 0) {
    std::vector<float> constant;
    std::stringstream parts(name.substr(9));
    std::string part;
    while (std::getline(parts, part, ',')) constant.push_back(std::stof(part));
    if (static_cast<int>(constant.size()) != spec.action_dim)
      throw UserError("--policy constant: needs " + std::to_string(spec.action_dim) + " values");
    policy = std::make_unique<ConstantPolicy>(constant);
  } else if (name == "zero") {
    policy = std::make_unique<ConstantPolicy>(std::vector<float>(spec.action_dim, 0.0f));
  } else if (name == "random") {
    policy = std::make_unique<UniformRandomPolicy>(o.seed, spec.action_dim);
  } else {
    throw UserError("--policy '" + name +
                    "': expected random, zero, constant:..., demonstrator:NAME or agent:RUN_DIR");
  }

  fs::create_directories(o.out_dir);
  FrameOptions frame_options;
  frame_options.png_dir = o.out_dir;
  if (o.video) frame_options.video_file = (fs::path(o.out_dir) / "episode.mp4").string();
  frame_options.every = o.every;
  frame_options.env_name = o.env;
  FrameWriter frames(frame_options, spec);
  EpisodeDriver driver(*env);
  EpisodeLimits limits;
  limits.max_steps = o.max_steps;
  EpisodeEnd end = driver.run(*policy, {o.seed, o.split == "test" ? Split::test : Split::train, o.flow},
                              {&frames}, limits);
  std::fprintf(stderr, "episode ended: %s after %.1f s\n", to_string(end.result.outcome), env->scene().time);
  env->close();
  return frames.written();
}

}  // namespace priorlab
