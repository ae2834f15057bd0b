// Components that break their contracts at run time, on purpose, for the host's fault tests
// (docs/testing.md, "Faults the suite provokes"): an environment that throws, writes past its
// observation, answers NaN or crashes at a given step, and a prior whose answers turn NaN after
// a given number of queries. Each strikes mid-run, after the first checkpoint, so that the tests
// also see what a fault leaves on disk.
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <thread>

#include "priorlab/abi.h"
#include "priorlab/environment.h"
#include "priorlab/prior.h"

namespace {

using priorlab::StepResult;

[[noreturn]] void fail_hard() {
  throw std::runtime_error("a noexcept path of the simulator threw (as asked)");
}
// As a destructor that throws: the exception cannot leave a noexcept function.
void fail_inside_noexcept() noexcept { fail_hard(); }

// A 3-float observation, one action, 50-step episodes; reward -a^2. `fault` strikes at the
// `at_step`-th step of the environment's life (0: never).
class FaultyEnv : public priorlab::Environment {
 public:
  FaultyEnv(const nlohmann::json& config, const priorlab::Context&)
      : fault_(config.value("fault", std::string("none"))), at_(config.value("at_step", 0L)) {
    spec_.name = "faulty_env";
    spec_.obs_shape = {3};
    spec_.obs_dtype = priorlab::DType::float32;
    spec_.action_dim = 1;
    spec_.action_names = {"a"};
    spec_.max_episode_steps = 50;
    spec_.step_seconds = 0.1;
  }
  const priorlab::EnvSpec& spec() const override { return spec_; }
  void reset(const priorlab::ResetOptions&, void* obs) override {
    t_ = 0;
    write(obs, 0.0f);
  }
  StepResult step(const float* action, void* obs) override {
    ++t_;
    ++lifetime_;
    StepResult r;
    r.reward = -static_cast<double>(action[0]) * action[0];
    write(obs, static_cast<float>(t_) / 50.0f);
    if (lifetime_ == at_) {
      if (fault_ == "throw") throw std::runtime_error("the simulator lost its connection (as asked)");
      if (fault_ == "overflow")
        std::memset(static_cast<unsigned char*>(obs) + 12, 0, 8);  // 2 floats too many
      if (fault_ == "nan_reward") r.reward = std::numeric_limits<double>::quiet_NaN();
      if (fault_ == "nan_obs") static_cast<float*>(obs)[1] = std::numeric_limits<float>::infinity();
      if (fault_ == "segfault") std::raise(SIGSEGV);
      if (fault_ == "thread_throw")  // escapes a thread: std::terminate, unless the host reports it
        std::thread([] {
          throw std::runtime_error("a worker thread of the simulator failed (as asked)");
        }).join();
      if (fault_ == "noexcept_throw") fail_inside_noexcept();
    }
    if (t_ >= spec_.max_episode_steps) {
      r.truncated = true;
      r.outcome = priorlab::Outcome::timeout;
    }
    return r;
  }
  const priorlab::Scene& scene() const override { return scene_; }

 private:
  void write(void* obs, float x) {
    float* o = static_cast<float*>(obs);
    o[0] = x;
    o[1] = 1.0f - x;
    o[2] = 0.5f;
  }
  priorlab::EnvSpec spec_;
  priorlab::Scene scene_;
  std::string fault_;
  long at_, t_ = 0, lifetime_ = 0;
};

// Answers mean 0, std 1 for the first `good_queries` queries, then `answer` (nan, inf or a std of
// zero). Fitting it does nothing (`diverge`: its fit reports a NaN loss).
class NanPrior : public priorlab::Prior {
 public:
  NanPrior(const nlohmann::json& config, const priorlab::Context& context)
      : good_(config.value("good_queries", 0L)),
        answer_(config.value("answer", std::string("nan"))),
        diverge_(config.value("diverge", false)),
        dim_(context.env_spec ? context.env_spec->action_dim : 1) {}
  priorlab::PriorFitReport fit(const std::string&, const std::string&) override {
    return {{{"train_nll", diverge_ ? std::numeric_limits<double>::quiet_NaN() : 0.0}}, ""};
  }
  void query(const void*, int n, float* mean, float* std) const override {
    const bool bad = ++queries_ > good_;
    for (int i = 0; i < n * dim_; ++i) {
      mean[i] = bad && answer_ == "nan"   ? std::numeric_limits<float>::quiet_NaN()
                : bad && answer_ == "inf" ? std::numeric_limits<float>::infinity()
                                          : 0.0f;
      std[i] = bad && answer_ == "zero_std" ? 0.0f : 1.0f;
    }
  }
  void save(const std::string& dir) const override { std::ofstream(dir + "/nan_prior.txt") << "fitted\n"; }
  void load(const std::string& dir) override {
    if (!std::ifstream(dir + "/nan_prior.txt")) throw std::runtime_error(dir + "/nan_prior.txt: missing");
  }

 private:
  long good_;
  std::string answer_;
  bool diverge_;
  int dim_;
  mutable long queries_ = 0;
};

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor d{
      priorlab::kAbiVersion,
      "test_faulty",
      "0.1.0",
      {{priorlab::ComponentKind::environment, "faulty_env", "a tiny task that breaks at a given step (tests)",
        R"({"type": "object", "additionalProperties": false, "properties": {
             "fault": {"type": "string", "enum": ["none", "throw", "overflow", "nan_reward", "nan_obs", "segfault", "thread_throw", "noexcept_throw"], "default": "none"},
             "at_step": {"type": "integer", "minimum": 0, "default": 0, "description": "0: never"}}})",
        [](const nlohmann::json& config, const priorlab::Context& context) {
          return priorlab::make_component<priorlab::Environment, FaultyEnv>(config, context);
        }},
       {priorlab::ComponentKind::prior, "nan_prior", "answers NaN after a number of queries (tests)",
        R"({"type": "object", "additionalProperties": false, "properties": {
             "good_queries": {"type": "integer", "minimum": 0, "default": 0},
             "answer": {"type": "string", "enum": ["nan", "inf", "zero_std"], "default": "nan"},
             "diverge": {"type": "boolean", "default": false, "description": "the fit reports train_nll = NaN"}}})",
        [](const nlohmann::json& config, const priorlab::Context& context) {
          return priorlab::make_component<priorlab::Prior, NanPrior>(config, context);
        }}}};
  return &d;
}

}  // namespace
PRIORLAB_PLUGIN(describe)
