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
#include "priorlab/episode.h"
#include "sumo_env.h"

namespace priorlab::demonstrators {

struct Episode {
  std::vector<float> actions;
  std::vector<Scene> scenes;  // every step's scene (after the step), when asked for
  Outcome outcome = Outcome::running;
  double duration = 0;
  double ret = 0;
};

inline Episode run(Environment& env, Demonstrator& demo, const ResetOptions& options,
                   bool keep_scenes = false) {
  // What the tests look at per step: each action in range, and the scene after it when asked.
  struct Record : EpisodeObserver {
    Episode& e;
    bool keep_scenes;
    Record(Episode& episode, bool keep) : e(episode), keep_scenes(keep) {}
    void on_step(const Environment& env, const StepView& step) override {
      for (int d = 0; d < env.spec().action_dim; ++d) {
        EXPECT_GE(step.action[d], -1.0f);
        EXPECT_LE(step.action[d], 1.0f);
        e.actions.push_back(step.action[d]);
      }
      if (keep_scenes) e.scenes.push_back(env.scene());
    }
  };
  Episode e;
  Record record(e, keep_scenes);
  EpisodeDriver driver(env);
  DemonstratorPolicy policy(demo);
  EpisodeEnd end = driver.run(policy, options, {&record});
  EXPECT_FALSE(end.gave_up);
  e.ret = end.episode_return;
  e.outcome = end.result.outcome;
  e.duration = end.length * (env.spec().step_seconds > 0 ? env.spec().step_seconds : 1.0);
  return e;
}

struct Stats {
  int episodes = 0, successes = 0;
  double mean_duration = 0;
};

inline Stats evaluate(const std::string& scenario, const std::string& demonstrator, Split split, int flows,
                      const nlohmann::json& env_config = nlohmann::json::object()) {
  env_sumo::SumoEnv env(scenario, env_config);
  Context context;  // what the host gives a demonstrator: the environment's spec
  context.env_spec = &env.spec();
  auto demo = make_demonstrator(demonstrator, nlohmann::json::object(), context);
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

// Both left-turn styles on `flows` flows of a split: each succeeds at least min_successes
// times, and the conservative one is 3-6 s slower (paper: 4-5 s).
inline void expect_left_turn_styles(Split split, int flows, int min_successes) {
  Stats aggressive = evaluate("left_turn", "left_turn_aggressive", split, flows);
  Stats conservative = evaluate("left_turn", "left_turn_conservative", split, flows);
  EXPECT_GE(aggressive.successes, min_successes) << "of " << aggressive.episodes;
  EXPECT_GE(conservative.successes, min_successes) << "of " << conservative.episodes;
  EXPECT_GE(conservative.mean_duration, aggressive.mean_duration + 3.0)
      << aggressive.mean_duration << " vs " << conservative.mean_duration;
  EXPECT_LE(conservative.mean_duration, aggressive.mean_duration + 6.0)
      << aggressive.mean_duration << " vs " << conservative.mean_duration;
  EXPECT_GT(aggressive.mean_duration, 8.0);
  EXPECT_LT(conservative.mean_duration, 30.0);
}

}  // namespace priorlab::demonstrators
