// The C++ side of the Python determinism test: runs one episode of an environment plugin through
// the episode driver and prints, per observation, its SHA-256 (reset's first, then each step's
// with reward, terminated, truncated and outcome), for test_env.py to compare byte for byte.
//   env_trace PLUGIN_DIR ENV CONFIG_JSON SEED SPLIT FLOW STEPS A0 [A1 ...]
// The action is constant: A0 A1 ... in [-1, 1].
#include <cstdio>
#include <string>
#include <vector>

#include "core/plugin_registry.h"
#include "core/sha256.h"
#include "priorlab/episode.h"

using namespace priorlab;

namespace {
struct Printer : EpisodeObserver {
  std::size_t bytes;
  explicit Printer(std::size_t b) : bytes(b) {}
  static std::string hash(const void* p, std::size_t n) {
    Sha256 h;
    h.update(p, n);
    return h.hex();
  }
  void on_begin(const Environment&, const void* obs) override {
    std::printf("reset %s\n", hash(obs, bytes).c_str());
  }
  void on_step(const Environment&, const StepView& v) override {
    std::printf("step %s %.17g %d %d %s\n", hash(v.next_obs, bytes).c_str(), v.result.reward,
                v.result.terminated ? 1 : 0, v.result.truncated ? 1 : 0, to_string(v.result.outcome));
  }
};
}  // namespace

int main(int argc, char** argv) {
  if (argc < 9) {
    std::fprintf(stderr, "usage: env_trace PLUGIN_DIR ENV CONFIG_JSON SEED SPLIT FLOW STEPS A0 [A1 ...]\n");
    return 2;
  }
  try {
    PluginRegistry registry;
    registry.load_directories({argv[1]});
    json block = json::parse(argv[3]);
    block["name"] = argv[2];
    Context ctx;
    ctx.factory = &registry;
    auto env = registry.create_as<Environment>(ComponentKind::environment, block, ctx);
    ResetOptions options;
    options.seed = std::stoull(argv[4]);
    options.split = std::string(argv[5]) == "test" ? Split::test : Split::train;
    options.flow = std::stoi(argv[6]);
    EpisodeLimits limits;
    limits.max_steps = std::stol(argv[7]);
    std::vector<float> action;
    for (int i = 8; i < argc; ++i) action.push_back(std::stof(argv[i]));
    EpisodeDriver driver(*env);
    ConstantPolicy policy(action);
    Printer printer(env->spec().obs_bytes());
    driver.run(policy, options, {&printer}, limits);
    env->close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "env_trace: %s\n", e.what());
    return 1;
  }
  return 0;
}
