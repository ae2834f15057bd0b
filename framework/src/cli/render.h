// `priorlab env render`: an episode as PNG frames (and MP4) for people to look at.
#pragma once

#include <string>

#include "core/json_util.h"
#include "core/plugin_registry.h"

namespace priorlab {

struct RenderOptions {
  std::string env;
  json env_config = json::object();
  std::string policy = "random";  // random | zero | constant:A0,A1 | demonstrator:NAME | agent:RUN_DIR
  std::string policy_config;      // demonstrator config as JSON
  std::string out_dir;
  int max_steps = 600;
  int every = 1;
  std::uint64_t seed = 0;
  int flow = -1;
  std::string split = "train";
  bool video = false;
};

// Returns the number of frames written.
int render_episode(PluginRegistry& registry, const RenderOptions& options);

}  // namespace priorlab
