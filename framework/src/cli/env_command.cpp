// priorlab env render: an episode as PNG frames (and an MP4) for people to look at.
#include <cstdio>
#include <memory>

#include "cli/cli.h"
#include "cli/render.h"

namespace priorlab::cli {

void add_env_command(CLI::App& app, Host& host) {
  auto* env = app.add_subcommand("env", "Environment tools");
  env->require_subcommand(1);
  auto* render = env->add_subcommand(
      "render", "Write PNG frames (and an MP4) of an episode: bird's-eye view beside a wider top view");
  struct Options {
    RenderOptions render;
    std::string env_config;
  };
  auto o = std::make_shared<Options>();
  render->add_option("--env", o->render.env, "Environment name")->required();
  render->add_option("--config", o->env_config, "Environment config as JSON");
  render->add_option(
      "--policy", o->render.policy,
      "random, zero, constant:A0,A1, demonstrator:NAME or agent:RUN_DIR (the run's agent with its "
      "prior and demonstrations, at its last checkpoint)");
  render->add_option("--policy-config", o->render.policy_config, "Demonstrator config as JSON");
  render->add_option("--out", o->render.out_dir, "Output folder")->required();
  render->add_option("--steps", o->render.max_steps, "At most this many steps");
  render->add_option("--every", o->render.every, "Write every Nth frame")->check(CLI::PositiveNumber);
  render->add_option("--seed", o->render.seed, "Episode seed");
  render->add_option("--flow", o->render.flow, "Flow index (default: from the seed)");
  render->add_option("--split", o->render.split, "train or test")->check(CLI::IsMember({"train", "test"}));
  render->add_flag("--video", o->render.video, "Also write episode.mp4");
  render->callback([o, &host] {
    o->render.env_config = parse_json_option(o->env_config, "--config");
    int frames = render_episode(host.plugins(), o->render);
    std::fprintf(stderr, "wrote %d frame(s) to %s\n", frames, o->render.out_dir.c_str());
  });
}

}  // namespace priorlab::cli
