// A plugin that lives outside the build's plugin folder (found through plugin_paths or
// PRIORLAB_PLUGIN_PATH): a random agent that can be slowed down (so that tests can interrupt a
// running stage) and that can fail on purpose at a given step (so that tests can check that a
// failed run is recorded and the other runs carry on, or that a NaN loss stops the run).
// Beside it, a task whose best setting is known, for the adaptive search's tests: test_bowl pays
// -(a - target)^2 (plus seeded noise) each step, and test_constant always plays its `value`.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

#include "priorlab/abi.h"
#include "priorlab/agent.h"
#include "priorlab/environment.h"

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

class Bowl : public priorlab::Environment {
 public:
  Bowl(const nlohmann::json& config, const priorlab::Context&)
      : target_(config.value("target", 0.3)), noise_(config.value("noise", 0.05)) {
    spec_.name = "test_bowl";
    spec_.obs_shape = {1};
    spec_.action_dim = 1;
    spec_.max_episode_steps = config.value("steps", 10);
  }
  const priorlab::EnvSpec& spec() const override { return spec_; }
  void reset(const priorlab::ResetOptions& options, void* obs) override {
    rng_.seed(options.seed);
    t_ = 0;
    static_cast<float*>(obs)[0] = 0.0f;
  }
  priorlab::StepResult step(const float* action, void* obs) override {
    std::normal_distribution<double> noise(0.0, noise_);
    priorlab::StepResult r;
    const double miss = action[0] - target_;
    r.reward = -miss * miss + noise(rng_);
    r.truncated = ++t_ >= spec_.max_episode_steps;
    if (r.truncated) r.outcome = priorlab::Outcome::timeout;
    static_cast<float*>(obs)[0] = static_cast<float>(t_);
    return r;
  }
  const priorlab::Scene& scene() const override { return scene_; }

 private:
  priorlab::EnvSpec spec_;
  priorlab::Scene scene_;
  double target_, noise_;
  int t_ = 0;
  std::mt19937_64 rng_;
};

class Constant : public priorlab::Agent {
 public:
  Constant(const nlohmann::json& config, const priorlab::Context&)
      : value_(config.value("value", 0.0f)), sleep_us_(config.value("sleep_us", 0)) {}
  void act(const void*, priorlab::ActMode, float* action) override {
    // Slowed on request, so that a search's watcher sees the run while it trains (pruning tests).
    if (sleep_us_ > 0) std::this_thread::sleep_for(std::chrono::microseconds(sleep_us_));
    action[0] = value_;
  }
  priorlab::Metrics observe(const priorlab::Transition&) override { return {}; }
  void save(const std::string& dir) const override { std::ofstream(dir + "/value.txt") << value_ << "\n"; }
  void load(const std::string&) override {}

 private:
  float value_;
  int sleep_us_;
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
        }},
       {priorlab::ComponentKind::environment, "test_bowl",
        "pays -(a - target)^2 plus seeded noise each step (the adaptive search's tests)",
        R"({"type": "object", "additionalProperties": false, "properties": {
             "target": {"type": "number", "default": 0.3},
             "noise": {"type": "number", "minimum": 0, "default": 0.05},
             "steps": {"type": "integer", "minimum": 1, "default": 10}}})",
        [](const nlohmann::json& config, const priorlab::Context& context) {
          return priorlab::make_component<priorlab::Environment, Bowl>(config, context);
        }},
       {priorlab::ComponentKind::agent, "test_constant", "always plays `value` (the adaptive search's tests)",
        R"({"type": "object", "additionalProperties": false, "properties": {
             "value": {"type": "number", "minimum": -1, "maximum": 1, "default": 0},
             "sleep_us": {"type": "integer", "minimum": 0, "default": 0}}})",
        [](const nlohmann::json& config, const priorlab::Context& context) {
          return priorlab::make_component<priorlab::Agent, Constant>(config, context);
        }}}};
  return &d;
}

}  // namespace
PRIORLAB_PLUGIN(describe)
