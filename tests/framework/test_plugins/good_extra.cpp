// A plugin that lives outside the build's plugin folder (found through plugin_paths or
// PRIORLAB_PLUGIN_PATH): a random agent that can be slowed down (so that tests can interrupt a
// running stage) and that can fail on purpose at a given step (so that tests can check that a
// failed run is recorded and the other runs carry on, or that a NaN loss stops the run).
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

#include "priorlab/abi.h"
#include "priorlab/agent.h"

namespace {

class FailingAgent : public priorlab::Agent {
 public:
  FailingAgent(const nlohmann::json& config, const priorlab::Context& context)
      : fail_at_(config.value("fail_at_step", 0L)),
        sleep_us_(config.value("sleep_us", 0)),
        how_(config.value("how", std::string("throw"))),
        dim_(context.env_spec ? context.env_spec->action_dim : 1),
        rng_(context.seed) {}
  void act(const void*, priorlab::ActMode mode, float* action) override {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int i = 0; i < dim_; ++i) action[i] = mode == priorlab::ActMode::deterministic ? 0.0f : u(rng_);
  }
  priorlab::Metrics observe(const priorlab::Transition&) override {
    if (sleep_us_ > 0) std::this_thread::sleep_for(std::chrono::microseconds(sleep_us_));
    if (++steps_ == fail_at_) {
      if (how_ == "abort") std::abort();
      if (how_ == "nan_loss") return {{"loss", std::nan("")}};
      throw std::runtime_error("failing agent failed at step " + std::to_string(steps_) + " as asked");
    }
    return {};
  }
  void save(const std::string& dir) const override {
    std::ofstream(dir + "/state.txt") << steps_ << "\n" << rng_;
  }
  void load(const std::string& dir) override {
    std::ifstream in(dir + "/state.txt");
    in >> steps_ >> rng_;
    if (!in) throw std::runtime_error(dir + "/state.txt: unreadable");
  }

 private:
  long fail_at_;
  int sleep_us_;
  std::string how_;
  int dim_;
  std::mt19937_64 rng_;
  long steps_ = 0;
};

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor d{
      priorlab::kAbiVersion,
      "test_extra",
      "0.1.0",
      {{priorlab::ComponentKind::agent, "test_agent", "random actions, slowed or failing on request (tests)",
        R"({"type": "object", "additionalProperties": false, "properties": {
             "fail_at_step": {"type": "integer", "minimum": 0, "default": 0, "description": "0: never"},
             "sleep_us": {"type": "integer", "minimum": 0, "default": 0},
             "how": {"type": "string", "enum": ["throw", "abort", "nan_loss"], "default": "throw"}}})",
        [](const nlohmann::json& config, const priorlab::Context& context) {
          return priorlab::make_component<priorlab::Agent, FailingAgent>(config, context);
        }}}};
  return &d;
}

}  // namespace
PRIORLAB_PLUGIN(describe)
