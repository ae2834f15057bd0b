// The agent interface: a learner that acts, observes transitions and updates itself (Acme's
// actor + learner behind one object; the host's environment loop drives it).
#pragma once

#include <chrono>
#include <map>
#include <string>

#include "priorlab/environment.h"

namespace priorlab {

// One transition as the host's loop hands it over. Pointers are valid during the call only:
// an agent that keeps data copies it (into its replay buffer, once).
struct Transition {
  const void* obs = nullptr;      // spec().obs_bytes()
  const float* action = nullptr;  // action_dim values in [-1, 1]
  double reward = 0;
  const void* next_obs = nullptr;
  bool terminated = false;
  bool truncated = false;
  bool episode_start = false;  // obs is the first of an episode
};

enum class ActMode { explore, deterministic };

using Metrics = std::map<std::string, double>;

// f(), its wall time in seconds added to `into` when it returns or throws: the one stopwatch of
// updates.csv's time split (the agents' Agent::profile parts, the loop's observe, act and
// environment times). Two steady-clock reads a call, about 50 ns.
template <class F>
decltype(auto) add_wall_time(double& into, F&& f) {
  struct Add {
    double& into;
    std::chrono::steady_clock::time_point start;
    ~Add() { into += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  } const add{into, std::chrono::steady_clock::now()};
  return f();
}

class Agent {
 public:
  virtual ~Agent() = default;
  virtual void act(const void* obs, ActMode mode, float* action) = 0;
  // Stores the transition and trains when the agent's schedule says so; returns the metrics of
  // any update it made (empty when none).
  virtual Metrics observe(const Transition& transition) = 0;
  // Everything needed to continue exactly: networks, optimisers, buffers, RNG, counters.
  virtual void save(const std::string& dir) const = 0;
  virtual void load(const std::string& dir) = 0;
  // The acting policy alone, what act() needs (the train stage keeps the policy with the best
  // training return this way, the eval stage can test it): no replay, optimisers or counters.
  // The default is the whole state; agents with large state override both.
  virtual void save_policy(const std::string& dir) const { save(dir); }
  virtual void load_policy(const std::string& dir) { load(dir); }
  // Where the agent's time went since the last reset_profile(), in seconds, by part, the parts
  // disjoint: "update_s" (its gradient updates, the batch's sampling included) and "prior_s"
  // (its queries of the expert prior). The train stage writes them into updates.csv beside the
  // loop's own parts (docs/run_folder.md); an agent that reports none leaves those cells empty.
  virtual std::map<std::string, double> profile() const { return {}; }
  virtual void reset_profile() {}
};

}  // namespace priorlab
