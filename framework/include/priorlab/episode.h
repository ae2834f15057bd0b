// The episode loop: one driver runs every episode priorlab runs (training, evaluation,
// demonstrations, benchmarks, rendering, the plugins' own tools). A caller brings a Policy (who
// acts) and observers (what it keeps: transitions for an agent, metrics rows, dynamics series,
// demonstration frames, progress, video frames); the driver owns the reset-act-step order and the
// observation buffers, so that order is written once.
//
// Per episode: reset -> on_begin -> repeat { act (false: give up, no step) -> step -> on_step }
// until the episode is done, `max_steps` steps were taken, or `stop()` says so -> on_end.
//
// The driver is also where a faulty component is caught, whoever runs the loop: an action or a
// reward that is not finite, a float observation with a NaN or infinity, an environment that
// writes past its observation buffer (guard bytes after it), and an exception from the
// environment, each become one exception naming the component, the step and what was wrong.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "priorlab/agent.h"
#include "priorlab/demonstrator.h"
#include "priorlab/environment.h"

namespace priorlab {

// A number that has to be finite was not (an action, a reward, an observation, an agent's loss,
// a prior's answer). The message names which and where; the train stage adds the run's step and
// its last good checkpoint.
class NonFiniteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A component broke its contract at run time (threw, wrote out of its buffers). The message
// names the component.
class ComponentFault : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "nan", "inf" or "-inf", for messages.
inline std::string non_finite_name(double v) { return std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf"; }

// The first non-finite value of n floats (its index), or -1 when all are finite.
inline long first_non_finite(const float* values, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(values[i])) return static_cast<long>(i);
  return -1;
}

// Who acts in an episode.
class Policy {
 public:
  virtual ~Policy() = default;
  virtual void begin_episode(const Environment& env) { (void)env; }
  // Writes spec().action_dim values in [-1, 1] for `obs`; false: give up (the episode ends
  // without a step, e.g. a person pressed Escape).
  virtual bool act(const void* obs, const Environment& env, float* action) = 0;
};

// An agent's policy, exploring (training) or deterministic (testing).
class AgentPolicy : public Policy {
 public:
  AgentPolicy(Agent& agent, ActMode mode) : agent_(agent), mode_(mode) {}
  bool act(const void* obs, const Environment&, float* action) override {
    agent_.act(obs, mode_, action);
    return true;
  }

 private:
  Agent& agent_;
  ActMode mode_;
};

// A demonstrator: it sees the privileged scene.
class DemonstratorPolicy : public Policy {
 public:
  explicit DemonstratorPolicy(Demonstrator& demonstrator) : demonstrator_(demonstrator) {}
  void begin_episode(const Environment& env) override { demonstrator_.begin_episode(env.scene()); }
  bool act(const void* obs, const Environment& env, float* action) override {
    return demonstrator_.act(obs, env.scene(), action);
  }

 private:
  Demonstrator& demonstrator_;
};

// The same action every step.
class ConstantPolicy : public Policy {
 public:
  explicit ConstantPolicy(std::vector<float> action) : action_(std::move(action)) {}
  bool act(const void*, const Environment&, float* action) override {
    for (std::size_t d = 0; d < action_.size(); ++d) action[d] = action_[d];
    return true;
  }

 private:
  std::vector<float> action_;
};

// Every dimension uniform in [-1, 1], drawn in dimension order from one mt19937_64 stream that
// lives across episodes.
class UniformRandomPolicy : public Policy {
 public:
  UniformRandomPolicy(std::uint64_t seed, int action_dim) : rng_(seed), dim_(action_dim) {}
  bool act(const void*, const Environment&, float* action) override {
    for (int d = 0; d < dim_; ++d) action[d] = uniform_(rng_);
    return true;
  }

 private:
  std::mt19937_64 rng_;
  std::uniform_real_distribution<float> uniform_{-1.0f, 1.0f};
  int dim_;
};

// A policy written as a function (the tools' scripted speeds, a test's sequence).
class FunctionPolicy : public Policy {
 public:
  using Act = std::function<bool(const void* obs, const Environment& env, float* action)>;
  explicit FunctionPolicy(Act act) : act_(std::move(act)) {}
  bool act(const void* obs, const Environment& env, float* action) override { return act_(obs, env, action); }

 private:
  Act act_;
};

// One step as observers see it: the observation acted on, the action, what the step returned and
// the observation after it. `index` counts steps within the episode from 1; `first` is the first.
struct StepView {
  const void* obs;
  const float* action;
  const StepResult& result;
  const void* next_obs;
  long index;
  bool first;
  // The step as an agent learns from it.
  Transition transition() const {
    return {obs, action, result.reward, next_obs, result.terminated, result.truncated, first};
  }
};

// How an episode ended. `result` is the last step's (outcome running when no step finished it).
struct EpisodeEnd {
  StepResult result;
  double episode_return = 0;  // the sum of the step rewards, in step order
  long length = 0;            // steps taken
  bool gave_up = false;       // the policy gave up
  bool stopped = false;       // stop() ended it before the environment did
  bool done() const { return result.done(); }
};

class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  virtual void on_begin(const Environment& env, const void* obs) { (void)env, (void)obs; }
  virtual void on_step(const Environment& env, const StepView& step) { (void)env, (void)step; }
  virtual void on_end(const Environment& env, const EpisodeEnd& end) { (void)env, (void)end; }
};

// Training: every step goes to the agent as a transition; the metrics of the update it made, if
// any, are there for the observers after this one.
class AgentFeed : public EpisodeObserver {
 public:
  explicit AgentFeed(Agent& agent) : agent_(agent) {}
  // An update whose loss, gradient norm or any other metric is not finite stops the loop here,
  // before the next checkpoint could save what it did to the networks.
  void on_step(const Environment&, const StepView& step) override {
    metrics_ = add_wall_time(observe_s_, [&] { return agent_.observe(step.transition()); });
    for (const auto& [name, value] : metrics_)
      if (!std::isfinite(value))
        throw NonFiniteError("the agent's update gave " + name + " = " + non_finite_name(value));
  }
  const Metrics& metrics() const { return metrics_; }
  // The wall time spent in the agent's observe() (storing, the prior, its updates) so far.
  double observe_s() const { return observe_s_; }

 private:
  Agent& agent_;
  Metrics metrics_;
  double observe_s_ = 0;
};

// Throughput loops: the wall time from the first episode's first observation to the last
// episode's end, and within it the resets (a new simulation and its warm-up: from one episode's
// end to the next one's first observation), so that steps are timed apart from resets. The
// environment's profile() is reset at the first observation too.
class ResetTimer : public EpisodeObserver {
 public:
  explicit ResetTimer(Environment& env) : env_(env) {}
  void on_begin(const Environment&, const void*) override {
    const auto now = Clock::now();
    if (!started_) {
      env_.reset_profile();
      start_ = Clock::now();
      started_ = true;
    } else {
      reset_s_ += std::chrono::duration<double>(now - ended_).count();
      ++resets_;
    }
  }
  void on_end(const Environment&, const EpisodeEnd&) override { ended_ = Clock::now(); }
  double elapsed_s() const { return std::chrono::duration<double>(ended_ - start_).count(); }
  double reset_s() const { return reset_s_; }
  long resets() const { return resets_; }  // the timed ones: every reset after the first

 private:
  using Clock = std::chrono::steady_clock;
  Environment& env_;
  Clock::time_point start_, ended_;
  bool started_ = false;
  double reset_s_ = 0;
  long resets_ = 0;
};

struct EpisodeLimits {
  long max_steps = -1;         // steps at most (< 0: the environment's own end)
  std::function<bool()> stop;  // asked after every step that did not end the episode
};

class EpisodeDriver {
 public:
  explicit EpisodeDriver(Environment& env)
      : env_(env),
        bytes_(env.spec().obs_bytes()),
        obs_(bytes_ + kGuardBytes),
        next_(bytes_ + kGuardBytes),
        action_(static_cast<std::size_t>(env.spec().action_dim)) {
    for (auto* buffer : {&obs_, &next_}) std::memset(buffer->data() + bytes_, kGuardByte, kGuardBytes);
  }

  Environment& env() { return env_; }

  // Where the loop's time went over every run() so far, in seconds: the environment's resets and
  // steps, and the policy's actions (the train stage's time split in updates.csv).
  struct Times {
    double env_s = 0, act_s = 0;
  };
  const Times& times() const { return times_; }

  EpisodeEnd run(Policy& policy, const ResetOptions& reset,
                 const std::vector<EpisodeObserver*>& observers = {}, const EpisodeLimits& limits = {}) {
    EpisodeEnd end;
    add_wall_time(times_.env_s, [&] { guarded("reset", 0, [&] { env_.reset(reset, obs_.data()); }); });
    check_observation(obs_, "reset", 0);
    policy.begin_episode(env_);
    for (auto* o : observers) o->on_begin(env_, obs_.data());
    const std::size_t dims = action_.size();
    while (limits.max_steps < 0 || end.length < limits.max_steps) {
      if (!add_wall_time(times_.act_s, [&] { return policy.act(obs_.data(), env_, action_.data()); })) {
        end.gave_up = true;
        break;
      }
      const long step = end.length + 1;
      if (long d = first_non_finite(action_.data(), dims); d >= 0)
        throw NonFiniteError("the policy's action[" + std::to_string(d) + "] is " +
                             non_finite_name(action_[d]) + " at step " + std::to_string(step) +
                             " of an episode of '" + env_.spec().name + "'");
      add_wall_time(times_.env_s, [&] {
        guarded("step", step, [&] { end.result = env_.step(action_.data(), next_.data()); });
      });
      check_observation(next_, "step", step);
      if (!std::isfinite(end.result.reward))
        throw NonFiniteError("environment '" + env_.spec().name + "' returned reward " +
                             non_finite_name(end.result.reward) + " at step " + std::to_string(step));
      end.episode_return += end.result.reward;
      ++end.length;
      const StepView view{obs_.data(), action_.data(), end.result, next_.data(), end.length, end.length == 1};
      for (auto* o : observers) o->on_step(env_, view);
      std::swap(obs_, next_);
      if (end.result.done()) break;
      if (limits.stop && limits.stop()) {
        end.stopped = true;
        break;
      }
    }
    for (auto* o : observers) o->on_end(env_, end);
    return end;
  }

  // The observation after the last reset or step (spec().obs_bytes() bytes; the guard after it
  // is not part of it).
  const unsigned char* observation() const { return obs_.data(); }
  std::size_t observation_bytes() const { return bytes_; }

 private:
  // Bytes after each observation buffer that no environment may touch: an environment that
  // writes more than its spec says is caught at the step it did so, not by a crash later.
  static constexpr std::size_t kGuardBytes = 64;
  static constexpr unsigned char kGuardByte = 0xA5;

  // Runs the environment's reset or step; what it throws comes back naming it and the step.
  template <class F>
  void guarded(const char* what, long step, F&& call) {
    try {
      call();
    } catch (const NonFiniteError&) {
      throw;
    } catch (const std::exception& e) {
      throw ComponentFault("environment '" + env_.spec().name + "' failed in " + what +
                           (step > 0 ? " at step " + std::to_string(step) : std::string()) + ": " + e.what());
    }
  }

  void check_observation(const std::vector<unsigned char>& buffer, const char* what, long step) const {
    for (std::size_t i = 0; i < kGuardBytes; ++i)
      if (buffer[bytes_ + i] != kGuardByte)
        throw ComponentFault("environment '" + env_.spec().name + "' wrote past its observation of " +
                             std::to_string(bytes_) + " bytes in " + what +
                             (step > 0 ? " at step " + std::to_string(step) : std::string()) +
                             " (its spec's obs_shape and obs_dtype disagree with what it writes)");
    if (env_.spec().obs_dtype != DType::float32) return;
    const float* values = reinterpret_cast<const float*>(buffer.data());
    if (long i = first_non_finite(values, env_.spec().obs_elements()); i >= 0)
      throw NonFiniteError("environment '" + env_.spec().name + "' wrote observation[" + std::to_string(i) +
                           "] = " + non_finite_name(values[i]) + " in " + what +
                           (step > 0 ? " at step " + std::to_string(step) : std::string()));
  }

  Environment& env_;
  std::size_t bytes_;
  std::vector<unsigned char> obs_, next_;
  std::vector<float> action_;
  Times times_;
};

}  // namespace priorlab
