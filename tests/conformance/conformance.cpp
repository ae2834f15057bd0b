// The conformance harness: one suite of contract checks, registered for every component of the
// libraries under test, whatever plugin they come from (ours, or a third party's: the SDK's
// priorlab_add_plugin registers it as a ctest test of each plugin it builds).
//
//   priorlab-conformance [--library FILE]... [--plugin-path DIR]... [--config NAME=JSON]... [gtest flags]
//
// --library: the components under test are those of these files (default: every loaded
// component). --plugin-path: more folders to load libraries from, for the components a block
// nests (an actor-critic's regulariser); the installation's (or the build's) plugin folder and
// PRIORLAB_PLUGIN_PATH are always loaded. --config: a JSON object merged over the block of the
// component NAME (of any kind), to check it in a configuration of its own.
//
// Per kind (docs/plugin_authoring.md, "Conformance"):
//   environment   through the SDK's episode loop (priorlab/episode.h): observations fill no more
//                 than obs_bytes (its guard bytes stay untouched), rewards and float observations
//                 are finite; the same seed and actions give the same bytes, rewards and
//                 outcomes; episodes end by the cap.
//   agent         actions finite and in [-1, 1]; two agents with one seed act and learn alike;
//                 save then load into a fresh agent continues exactly as the saved one does;
//                 save_policy / load_policy act alike deterministically.
//   prior         a fit is finite, the answer finite with std > 0, the same seed fits the same
//                 bits, and save then load answers the same.
//   regulariser   terms finite, the actor term differentiable, its update's metrics finite, and
//                 save then load gives the same terms after the next update.
// Agents and priors run on a small vector task of the harness's own (4 floats, 2 actions) with
// demonstrations written by the harness and, where an agent needs an expert prior, a fixed
// Gaussian. A component's schema may carry "x-priorlab-conformance": an object merged over its
// defaults here, so that a test sees its updates within a few hundred steps (a short warm-up).
// Demonstrators are not here: each one drives its own task's environment, which no schema names.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/json_util.h"
#include "core/plugin_registry.h"
#include "priorlab/abi.h"
#include "priorlab/agent.h"
#include "priorlab/demo_file.h"
#include "priorlab/environment.h"
#include "priorlab/episode.h"
#include "priorlab/prior.h"
#ifdef PRIORLAB_CONFORMANCE_TORCH
#include <torch/torch.h>

#include "priorlab/torch/regulariser.h"
#endif

namespace priorlab::conformance {
namespace fs = std::filesystem;

namespace {

// Warnings are a component's business; errors fail the test that caused them.
class FailOnErrorLog : public Log {
 public:
  void write(LogLevel level, const std::string& source, const std::string& message) override {
    if (level >= LogLevel::error) ADD_FAILURE() << "error from " << source << ": " << message;
  }
};

PluginRegistry& registry() {
  static PluginRegistry r;
  return r;
}

std::map<std::string, json>& config_overrides() {
  static std::map<std::string, json> overrides;
  return overrides;
}

// This process's scratch folder, removed when the tests have run.
fs::path scratch_root() {
  return fs::temp_directory_path() / ("priorlab-conformance-" + std::to_string(::getpid()));
}

fs::path scratch(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string test = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : test)
    if (c == '/') c = '_';
  fs::path dir = scratch_root() / test / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The context every component under test is built with: one thread, the harness's registry as
// its factory (for nested blocks), errors failing the test.
Context harness_context(std::uint64_t seed, Log& log, const fs::path& work_dir,
                        const EnvSpec* spec = nullptr) {
  Context context;
  context.seed = seed;
  context.threads = 1;
  context.log = &log;
  context.factory = &registry();
  context.env_spec = spec;
  fs::create_directories(work_dir);
  context.work_dir = work_dir.string();
  return context;
}

// The component's block: its defaults with its "x-priorlab-conformance" object over them.
json block_of(const LoadedComponent& c) {
  json block = {{"name", c.name}};
  const json& doc = c.schema.document();
  if (doc.contains("x-priorlab-conformance") && doc["x-priorlab-conformance"].is_object())
    for (auto it = doc["x-priorlab-conformance"].begin(); it != doc["x-priorlab-conformance"].end(); ++it)
      block[it.key()] = it.value();
  if (auto o = config_overrides().find(c.name); o != config_overrides().end())
    for (auto it = o->second.begin(); it != o->second.end(); ++it) block[it.key()] = it.value();
  return block;
}

// ---- environments ----------------------------------------------------------------------------

// One episode's record: every observation's bytes, reward and outcome.
struct EpisodeTrace {
  std::vector<std::vector<unsigned char>> obs;
  std::vector<double> rewards;
  std::vector<std::string> outcomes;
  bool ended = false;
  long steps = 0;
};

// Up to max_steps steps from reset(seed) with uniform actions from action_seed, through the SDK's
// episode loop, which is also what checks the contracts a step can break: an observation written
// past obs_bytes (its guard bytes), a float observation or a reward that is not finite (it
// throws, naming the environment, the value and the step).
EpisodeTrace run_episode(Environment& env, std::uint64_t seed, std::uint64_t action_seed, long max_steps) {
  const std::size_t bytes = env.spec().obs_bytes();
  struct Recorder : EpisodeObserver {
    EpisodeTrace& t;
    std::size_t bytes;
    Recorder(EpisodeTrace& trace, std::size_t n) : t(trace), bytes(n) {}
    void record(const void* obs) {
      const auto* b = static_cast<const unsigned char*>(obs);
      t.obs.emplace_back(b, b + bytes);
    }
    void on_begin(const Environment&, const void* obs) override { record(obs); }
    void on_step(const Environment&, const StepView& step) override {
      record(step.next_obs);
      t.rewards.push_back(step.result.reward);
      t.outcomes.push_back(to_string(step.result.outcome));
    }
  };
  EpisodeTrace t;
  Recorder recorder(t, bytes);
  UniformRandomPolicy uniform(action_seed, env.spec().action_dim);
  EpisodeLimits limits;
  limits.max_steps = max_steps;
  EpisodeEnd end = EpisodeDriver(env).run(uniform, {seed, Split::train, -1}, {&recorder}, limits);
  t.ended = end.done();
  t.steps = end.length;
  return t;
}

class EnvironmentConformance : public ::testing::Test {
 public:
  explicit EnvironmentConformance(const LoadedComponent* c) : c_(c) {}

 protected:
  std::shared_ptr<Environment> make(std::uint64_t seed) {
    Context context = harness_context(seed, log_, scratch("env"));
    return registry().create_as<Environment>(ComponentKind::environment, block_of(*c_), context);
  }
  const LoadedComponent* c_;
  FailOnErrorLog log_;
};

class EnvironmentSpec : public EnvironmentConformance {
  using EnvironmentConformance::EnvironmentConformance;
  void TestBody() override {
    auto env = make(1);
    const EnvSpec& spec = env->spec();
    EXPECT_GT(spec.obs_bytes(), 0u);
    EXPECT_GT(spec.action_dim, 0);
    ASSERT_TRUE(spec.action_low.empty() ||
                spec.action_low.size() == static_cast<std::size_t>(spec.action_dim));
    ASSERT_EQ(spec.action_low.size(), spec.action_high.size());
    for (std::size_t d = 0; d < spec.action_low.size(); ++d)
      EXPECT_LT(spec.action_low[d], spec.action_high[d]);
    EXPECT_GE(spec.max_episode_steps, 0);
    env->close();
  }
};

// Episodes of seeds 11, 12, ... until 300 steps were taken (uniform actions end some early).
std::vector<EpisodeTrace> run_episodes(Environment& env) {
  const long cap = env.spec().max_episode_steps > 0 ? env.spec().max_episode_steps : 200;
  std::vector<EpisodeTrace> traces;
  long steps = 0;
  for (std::uint64_t e = 0; steps < 300 && e < 30; ++e) {
    traces.push_back(run_episode(env, 11 + e, 3 + e, std::min<long>(cap, 300 - steps)));
    steps += traces.back().steps;
  }
  return traces;
}

class EnvironmentBuffersAndDeterminism : public EnvironmentConformance {
  using EnvironmentConformance::EnvironmentConformance;
  void TestBody() override {
    auto env = make(1);
    std::vector<EpisodeTrace> first = run_episodes(*env);
    std::vector<EpisodeTrace> again = run_episodes(*env);  // the same seeds and actions again
    env->close();
    ASSERT_EQ(first.size(), again.size());
    for (std::size_t e = 0; e < first.size(); ++e) {
      const EpisodeTrace &a = first[e], &b = again[e];
      ASSERT_EQ(a.steps, b.steps) << "episode " << e;
      EXPECT_EQ(a.rewards, b.rewards) << "episode " << e;
      EXPECT_EQ(a.outcomes, b.outcomes) << "episode " << e;
      for (std::size_t i = 0; i < a.obs.size(); ++i)
        ASSERT_EQ(a.obs[i], b.obs[i]) << "episode " << e << ", observation " << i;
    }
  }
};

class EnvironmentEndsByItsCap : public EnvironmentConformance {
  using EnvironmentConformance::EnvironmentConformance;
  void TestBody() override {
    auto env = make(2);
    const long cap = env->spec().max_episode_steps;
    if (cap <= 0 || cap > 2000) GTEST_SKIP() << "no time cap within 2000 steps";
    EpisodeTrace t = run_episode(*env, 5, 7, cap + 1);
    env->close();
    EXPECT_TRUE(t.ended) << "not done after max_episode_steps = " << cap;
    EXPECT_LE(t.steps, cap);
  }
};

// ---- the harness's own task, demonstrations and prior -----------------------------------------

EnvSpec vector_task() {
  EnvSpec s;
  s.name = "conformance_vector";
  s.obs_shape = {4};
  s.obs_dtype = DType::float32;
  s.action_dim = 2;
  s.action_low = {-1.0f, -1.0f};
  s.action_high = {1.0f, 1.0f};
  s.action_names = {"push_x", "push_y"};
  s.max_episode_steps = 40;
  s.step_seconds = 0.1;
  return s;
}

// Deterministic dynamics on 4 floats: the state decays and the action pushes it.
void task_step(const float* obs, const float* action, float* next) {
  const float push[4] = {action[0], action[1], action[0] - action[1], action[0] + action[1]};
  for (int i = 0; i < 4; ++i) next[i] = std::tanh(0.9f * obs[i] + 0.3f * push[i]);
}
float task_reward(const float* obs) { return -(obs[0] * obs[0] + obs[1] * obs[1]); }
void task_start(std::uint64_t episode, float* obs) {
  std::mt19937_64 rng(episode * 7919 + 13);
  std::uniform_real_distribution<float> u(-0.8f, 0.8f);
  for (int i = 0; i < 4; ++i) obs[i] = u(rng);
}
// The demonstrator of the harness's task: push the state back towards the origin.
void expert(const float* obs, float* action) {
  action[0] = std::clamp(-obs[0], -1.0f, 1.0f);
  action[1] = std::clamp(-obs[1], -1.0f, 1.0f);
}

std::string write_demos(const fs::path& dir) {
  const EnvSpec spec = vector_task();
  const std::string path = (dir / "demos.h5").string();
  DemoWriter writer(path, spec, "conformance_expert", "scripted");
  for (int e = 0; e < 12; ++e) {
    DemoEpisode ep;
    ep.scenario = spec.name;
    ep.style = "scripted";
    ep.seed = static_cast<std::uint64_t>(e);
    ep.success = true;
    float obs[4], next[4], action[2];
    task_start(static_cast<std::uint64_t>(e), obs);
    for (int t = 0; t < 30; ++t) {
      expert(obs, action);
      const auto* bytes = reinterpret_cast<const unsigned char*>(obs);
      ep.obs.insert(ep.obs.end(), bytes, bytes + sizeof(obs));
      ep.actions.insert(ep.actions.end(), action, action + 2);
      task_step(obs, action, next);
      std::memcpy(obs, next, sizeof(obs));
      ++ep.length;
    }
    writer.add(ep);
  }
  writer.set_attempts(12);
  return path;
}

// The expert prior an agent under test gets when it needs one: N(expert(s), 0.3^2).
class FixedPrior : public Prior {
 public:
  PriorFitReport fit(const std::string&, const std::string&) override { return {}; }
  void query(const void* obs, int n, float* mean, float* std) const override {
    const auto* o = static_cast<const float*>(obs);
    for (int i = 0; i < n; ++i) {
      expert(o + 4 * i, mean + 2 * i);
      std[2 * i] = std[2 * i + 1] = 0.3f;
    }
  }
  void save(const std::string&) const override {}
  void load(const std::string&) override {}
};

// ---- agents ------------------------------------------------------------------------------------

class AgentConformance : public ::testing::Test {
 public:
  explicit AgentConformance(const LoadedComponent* c) : c_(c) {}

 protected:
  void SetUp() override {
    dir_ = scratch("agent");
    std::vector<SchemaError> errors;
    resolved_ = registry().resolve(ComponentKind::agent, block_of(*c_), &errors).as_block();
    for (const auto& e : errors) ADD_FAILURE() << c_->name << " " << e.pointer << ": " << e.message;
    needs_ = registry().needs(ComponentKind::agent, resolved_);
    if (needs_.demos || needs_.prior) demos_ = write_demos(dir_);
  }
  std::shared_ptr<Agent> make(const std::string& name) {
    Context context = harness_context(5, log_, dir_ / name, &spec_);
    if (needs_.prior) context.prior = std::make_shared<FixedPrior>();
    context.demonstrations = demos_;
    return registry().create_as<Agent>(ComponentKind::agent, resolved_, context);
  }
  // Drives agents in lockstep on the harness's task for `steps` transitions, starting at
  // transition `from`: every agent acts on the same observation, the first one's action is
  // taken, every agent observes the same transition. Returns false at the first difference.
  struct Lockstep {
    std::vector<float> obs = std::vector<float>(4), next = std::vector<float>(4);
    long t = 0, episode = 0;
    bool started = false;
  };
  ::testing::AssertionResult lockstep(const std::vector<Agent*>& agents, Lockstep& s, long steps) {
    for (long k = 0; k < steps; ++k, ++s.t) {
      const bool start = !s.started || s.t % spec_.max_episode_steps == 0;
      if (start) {
        task_start(static_cast<std::uint64_t>(s.episode++), s.obs.data());
        s.started = true;
      }
      std::vector<std::vector<float>> actions(agents.size(), std::vector<float>(2));
      for (std::size_t i = 0; i < agents.size(); ++i) {
        agents[i]->act(s.obs.data(), ActMode::explore, actions[i].data());
        for (float a : actions[i])
          if (!std::isfinite(a) || a < -1.0f || a > 1.0f)
            return ::testing::AssertionFailure() << "action " << a << " at transition " << s.t;
        if (actions[i] != actions[0])
          return ::testing::AssertionFailure() << "agent " << i << " acted otherwise at transition " << s.t;
      }
      task_step(s.obs.data(), actions[0].data(), s.next.data());
      Transition tr;
      tr.obs = s.obs.data();
      tr.action = actions[0].data();
      tr.reward = task_reward(s.next.data());
      tr.next_obs = s.next.data();
      tr.truncated = (s.t + 1) % spec_.max_episode_steps == 0;
      tr.episode_start = start;
      Metrics first;
      for (std::size_t i = 0; i < agents.size(); ++i) {
        Metrics m = agents[i]->observe(tr);
        for (const auto& [name, value] : m)
          if (!std::isfinite(value))
            return ::testing::AssertionFailure() << name << " = " << value << " at transition " << s.t;
        if (i == 0)
          first = m;
        else if (m != first)
          return ::testing::AssertionFailure() << "agent " << i << " learnt otherwise at transition " << s.t;
      }
      updates_ += first.empty() ? 0 : 1;
      std::swap(s.obs, s.next);
    }
    return ::testing::AssertionSuccess();
  }
  const LoadedComponent* c_;
  FailOnErrorLog log_;
  EnvSpec spec_ = vector_task();
  fs::path dir_;
  json resolved_;
  ComponentNeeds needs_;
  std::string demos_;
  long updates_ = 0;
};

class AgentDeterminism : public AgentConformance {
  using AgentConformance::AgentConformance;
  void TestBody() override {
    auto a = make("a"), b = make("b");
    Lockstep s;
    EXPECT_TRUE(lockstep({a.get(), b.get()}, s, 400));
    std::cout << "  " << c_->name << ": " << updates_ << " transitions with an update in 400\n";
  }
};

class AgentSaveLoad : public AgentConformance {
  using AgentConformance::AgentConformance;
  void TestBody() override {
    auto a = make("a");
    Lockstep s;
    ASSERT_TRUE(lockstep({a.get()}, s, 200));
    const fs::path saved = dir_ / "checkpoint";
    fs::create_directories(saved);
    a->save(saved.string());
    auto b = make("b");
    b->load(saved.string());
    EXPECT_TRUE(lockstep({a.get(), b.get()}, s, 200)) << "after load";

    const fs::path policy = dir_ / "policy";
    fs::create_directories(policy);
    a->save_policy(policy.string());
    auto c = make("c");
    c->load_policy(policy.string());
    float obs[4] = {0.3f, -0.2f, 0.1f, 0.5f}, act_a[2], act_c[2];
    a->act(obs, ActMode::deterministic, act_a);
    c->act(obs, ActMode::deterministic, act_c);
    EXPECT_EQ(std::vector<float>(act_a, act_a + 2), std::vector<float>(act_c, act_c + 2))
        << "save_policy / load_policy";
  }
};

// ---- priors ------------------------------------------------------------------------------------

class PriorConformance : public ::testing::Test {
 public:
  explicit PriorConformance(const LoadedComponent* c) : c_(c) {}

 protected:
  std::shared_ptr<Prior> make(const fs::path& dir) {
    Context context = harness_context(3, log_, dir, &spec_);
    return registry().create_as<Prior>(ComponentKind::prior, block_of(*c_), context);
  }
  std::vector<float> answers(const Prior& p) {
    std::vector<float> obs;
    for (int i = 0; i < 16; ++i) {
      float o[4];
      task_start(1000 + static_cast<std::uint64_t>(i), o);
      obs.insert(obs.end(), o, o + 4);
    }
    std::vector<float> mean(32), std(32);
    p.query(obs.data(), 16, mean.data(), std.data());
    mean.insert(mean.end(), std.begin(), std.end());
    return mean;
  }
  const LoadedComponent* c_;
  FailOnErrorLog log_;
  EnvSpec spec_ = vector_task();
};

class PriorFitQuerySaveLoad : public PriorConformance {
  using PriorConformance::PriorConformance;
  void TestBody() override {
    const fs::path dir = scratch("prior");
    const std::string demos = write_demos(dir);
    auto a = make(dir / "a"), b = make(dir / "b");
    PriorFitReport report = a->fit(demos, (dir / "a").string());
    for (const auto& [name, value] : report.final) EXPECT_TRUE(std::isfinite(value)) << name;
    b->fit(demos, (dir / "b").string());
    const std::vector<float> answer = answers(*a);
    for (std::size_t i = 0; i < answer.size(); ++i) ASSERT_TRUE(std::isfinite(answer[i])) << i;
    for (std::size_t i = 32; i < answer.size(); ++i) EXPECT_GT(answer[i], 0.0f) << "std " << i - 32;
    EXPECT_EQ(answer, answers(*b)) << "two fits with one seed";
    fs::create_directories(dir / "saved");
    a->save((dir / "saved").string());
    auto c = make(dir / "c");
    c->load((dir / "saved").string());
    EXPECT_EQ(answer, answers(*c)) << "after save and load";
  }
};

// ---- regularisers ------------------------------------------------------------------------------

#ifdef PRIORLAB_CONFORMANCE_TORCH
class RegulariserTermsSaveLoad : public ::testing::Test {
 public:
  explicit RegulariserTermsSaveLoad(const LoadedComponent* c) : c_(c) {}

 private:
  std::shared_ptr<Regulariser> make(const fs::path& dir) {
    Context context = harness_context(9, log_, dir, &spec_);
    context.prior = std::make_shared<FixedPrior>();
    return registry().create_as<Regulariser>(ComponentKind::regulariser, block_of(*c_), context);
  }
  static PolicyBatch batch(const torch::Tensor& mean_param) {
    torch::manual_seed(4);
    PolicyBatch b;
    b.mean = torch::tanh(mean_param);
    b.std = torch::full({8, 2}, 0.4f) + 0.1f * torch::sigmoid(mean_param);
    b.log_prob = -(b.mean * b.mean).sum(1);
    b.prior_mean = torch::zeros({8, 2});
    b.prior_std = torch::full({8, 2}, 0.3f);
    return b;
  }
  void TestBody() override {
    const fs::path dir = scratch("regulariser");
    auto a = make(dir / "a");
    torch::manual_seed(2);
    auto p = torch::randn({8, 2}).requires_grad_(true);
    RegulariserTerms t = a->terms(batch(p));
    ASSERT_TRUE(t.actor.defined() && t.value.defined() && t.measure.defined());
    EXPECT_TRUE(torch::isfinite(t.actor).all().item<bool>());
    EXPECT_TRUE(torch::isfinite(t.value).all().item<bool>());
    EXPECT_FALSE(t.value.requires_grad()) << "value_term must be detached";
    t.actor.mean().backward();
    ASSERT_TRUE(p.grad().defined()) << "the actor term carries no gradient to the policy";
    EXPECT_TRUE(torch::isfinite(p.grad()).all().item<bool>());
    for (const auto& [name, value] : a->update(t)) EXPECT_TRUE(std::isfinite(value)) << name;
    fs::create_directories(dir / "saved");
    a->save((dir / "saved").string());
    auto b = make(dir / "b");
    b->load((dir / "saved").string());
    auto q = p.detach();
    RegulariserTerms ta = a->terms(batch(q)), tb = b->terms(batch(q));
    EXPECT_TRUE(torch::equal(ta.actor, tb.actor)) << "after save and load";
    EXPECT_TRUE(torch::equal(ta.value, tb.value));
    EXPECT_EQ(a->update(ta), b->update(tb));
  }
  const LoadedComponent* c_;
  FailOnErrorLog log_;
  EnvSpec spec_ = vector_task();
};
#endif

// Listed, so that a library of demonstrators shows why nothing of it was checked.
class NotCovered : public ::testing::Test {
 public:
  explicit NotCovered(const LoadedComponent*) {}
  void TestBody() override {
    GTEST_SKIP() << "a demonstrator drives its own task's environment, which no schema names";
  }
};

template <class Test>
void add(const std::string& suite, const LoadedComponent* c, const char* check) {
  ::testing::RegisterTest(suite.c_str(), (c->name + "." + check).c_str(), nullptr, nullptr, c->file.c_str(),
                          0, [c]() -> ::testing::Test* { return new Test(c); });
}

}  // namespace

int register_tests(const std::vector<std::string>& libraries) {
  std::set<std::string> under_test;
  for (const auto& l : libraries) under_test.insert(fs::weakly_canonical(l).string());
  int n = 0;
  for (const LoadedComponent* c : registry().components()) {
    if (!under_test.empty() && !under_test.count(fs::weakly_canonical(c->file).string())) continue;
    switch (c->kind) {
      case ComponentKind::environment:
        add<EnvironmentSpec>("Environment", c, "SpecIsWellFormed");
        add<EnvironmentBuffersAndDeterminism>("Environment", c, "BuffersDeterminismFiniteness");
        add<EnvironmentEndsByItsCap>("Environment", c, "EndsByItsTimeCap");
        n += 3;
        break;
      case ComponentKind::agent:
        add<AgentDeterminism>("Agent", c, "ActsAndLearnsDeterministically");
        add<AgentSaveLoad>("Agent", c, "SaveAndLoadContinueExactly");
        n += 2;
        break;
      case ComponentKind::prior:
        add<PriorFitQuerySaveLoad>("Prior", c, "FitQuerySaveLoad");
        ++n;
        break;
      case ComponentKind::regulariser:
#ifdef PRIORLAB_CONFORMANCE_TORCH
        add<RegulariserTermsSaveLoad>("Regulariser", c, "TermsUpdateSaveLoad");
        ++n;
#endif
        break;
      case ComponentKind::demonstrator:
        add<NotCovered>("Demonstrator", c, "NotCovered");
        ++n;
        break;
    }
  }
  return n;
}

}  // namespace priorlab::conformance

int main(int argc, char** argv) {
  using namespace priorlab;
  ::testing::InitGoogleTest(&argc, argv);
  std::vector<std::string> libraries, paths = PluginRegistry::default_search_paths();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "--library" || arg == "--plugin-path") && i + 1 < argc) {
      (arg == "--library" ? libraries : paths).push_back(argv[++i]);
    } else if (arg == "--config" && i + 1 < argc) {
      const std::string spec = argv[++i];
      const auto eq = spec.find('=');
      json value;
      if (eq != std::string::npos) value = json::parse(spec.substr(eq + 1), nullptr, false);
      if (eq == std::string::npos || !value.is_object()) {
        std::cerr << "priorlab-conformance: --config " << spec << ": expected NAME={JSON object}\n";
        return 2;
      }
      conformance::config_overrides()[spec.substr(0, eq)] = value;
    } else {
      std::cerr << "priorlab-conformance: unknown argument '" << arg
                << "' (--library FILE, --plugin-path DIR, --config NAME=JSON, gtest flags)\n";
      return 2;
    }
  }
  PluginRegistry& registry = conformance::registry();
  registry.load_directories(paths);
  for (const auto& l : libraries) {
    const std::string file = std::filesystem::weakly_canonical(l).string();
    bool loaded = false;
    for (const LoadedComponent* c : registry.components())
      loaded |= std::filesystem::weakly_canonical(c->file).string() == file;
    if (!loaded && !registry.load_library(file)) {
      for (const auto& e : registry.errors()) std::cerr << "priorlab-conformance: " << e << "\n";
      return 2;
    }
  }
  const int n = conformance::register_tests(libraries);
  if (n == 0) {
    std::cerr << "priorlab-conformance: no component to test\n";
    return 2;
  }
  const int failed = RUN_ALL_TESTS();
  std::error_code ec;
  std::filesystem::remove_all(conformance::scratch_root(), ec);
  return failed;
}
