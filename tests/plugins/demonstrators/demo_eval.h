// Shared by the demonstrator tests: run one episode of a demonstrator in an environment, and
// success rate and mean duration over the flows of a split.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "catalog.h"
#include "priorlab/demonstrator.h"
#include "priorlab/environment.h"
#include "sumo_env.h"

namespace priorlab::demonstrators {

struct Episode {
  std::vector<float> actions;
  Outcome outcome = Outcome::running;
  double duration = 0;
  double ret = 0;
};

inline Episode run(Environment& env, Demonstrator& demo, const ResetOptions& options) {
  std::vector<unsigned char> obs(env.spec().obs_bytes());
  std::vector<float> action(env.spec().action_dim);
  env.reset(options, obs.data());
  demo.begin_episode(env.scene());
  Episode e;
  StepResult r;
  int steps = 0;
  do {
    EXPECT_TRUE(demo.act(obs.data(), env.scene(), action.data()));
    for (float a : action) {
      EXPECT_GE(a, -1.0f);
      EXPECT_LE(a, 1.0f);
    }
    e.actions.insert(e.actions.end(), action.begin(), action.end());
    r = env.step(action.data(), obs.data());
    e.ret += r.reward;
    ++steps;
  } while (!r.done());
  e.outcome = r.outcome;
  e.duration = steps * (env.spec().step_seconds > 0 ? env.spec().step_seconds : 1.0);
  return e;
}

struct Stats {
  int episodes = 0, successes = 0;
  double mean_duration = 0;
};

inline Stats evaluate(const std::string& scenario, const std::string& demonstrator, Split split,
                      int flows, const nlohmann::json& env_config = nlohmann::json::object()) {
  env_sumo::SumoEnv env(scenario, env_config);
  auto demo = make_demonstrator(demonstrator, nlohmann::json::object());
  Stats s;
  double total = 0;
  for (int f = 0; f < flows; ++f) {
    Episode e = run(env, *demo, {static_cast<std::uint64_t>(f), split, f});
    ++s.episodes;
    if (e.outcome == Outcome::success) {
      ++s.successes;
      total += e.duration;
    }
  }
  s.mean_duration = s.successes ? total / s.successes : 0;
  return s;
}

// Every step's scene (after the step) of one episode.
struct Trace {
  std::vector<Scene> scenes;
  Outcome outcome = Outcome::running;
};

inline Trace trace(Environment& env, Demonstrator& demo, const ResetOptions& options) {
  std::vector<unsigned char> obs(env.spec().obs_bytes());
  std::vector<float> action(env.spec().action_dim);
  env.reset(options, obs.data());
  demo.begin_episode(env.scene());
  Trace t;
  StepResult r;
  do {
    demo.act(obs.data(), env.scene(), action.data());
    r = env.step(action.data(), obs.data());
    t.scenes.push_back(env.scene());
  } while (!r.done());
  t.outcome = r.outcome;
  return t;
}

}  // namespace priorlab::demonstrators
