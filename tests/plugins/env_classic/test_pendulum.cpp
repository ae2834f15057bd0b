// Pendulum against Gymnasium's Pendulum-v1, computed by hand; determinism; loading via the host.
#include <gtest/gtest.h>

#include <cmath>

#include "host_fixture.h"
#include "pendulum.h"

using namespace priorlab;
using priorlab::classic::Pendulum;

namespace {
constexpr double kPi = 3.14159265358979323846;
Pendulum make() { return Pendulum(nlohmann::json{{"g", 10.0}, {"max_episode_steps", 200}}); }
}  // namespace

TEST(Pendulum, OneStepMatchesGymnasiumByHand) {
  Pendulum p = make();
  float obs[3];
  p.set_state(1.0, 0.0, obs);
  float a = 0.0f;
  StepResult r = p.step(&a, obs);
  // thdot' = 0 + (3*10/2 * sin 1 + 0) * 0.05 = 0.75 sin 1; th' = 1 + 0.05 thdot'
  double thdot = 0.75 * std::sin(1.0);
  EXPECT_NEAR(obs[2], thdot, 1e-6);
  EXPECT_NEAR(obs[0], std::cos(1.0 + 0.05 * thdot), 1e-6);
  EXPECT_NEAR(obs[1], std::sin(1.0 + 0.05 * thdot), 1e-6);
  EXPECT_DOUBLE_EQ(r.reward, -1.0);  // cost of the state before the step: 1^2
  // Full torque: a = 1 -> u = 2 N m; cost 0.001 * 4 added; 3/(m l^2) u dt = 0.3 on thdot.
  p.set_state(0.0, 1.0, obs);
  a = 1.0f;
  r = p.step(&a, obs);
  EXPECT_NEAR(r.reward, -(0.1 * 1.0 + 0.004), 1e-12);
  EXPECT_NEAR(obs[2], 1.3, 1e-6);
}

TEST(Pendulum, AngleIsNormalisedAndSpeedClipped) {
  Pendulum p = make();
  float obs[3];
  p.set_state(2 * kPi + 0.5, 0.0, obs);  // same as 0.5 rad
  float a = 0.0f;
  EXPECT_NEAR(p.step(&a, obs).reward, -0.25, 1e-9);
  p.set_state(kPi / 2, 7.9, obs);
  a = 1.0f;
  p.step(&a, obs);
  EXPECT_FLOAT_EQ(obs[2], 8.0f);  // clipped at max_speed
}

TEST(Pendulum, EpisodesTruncateAt200Steps) {
  Pendulum p = make();
  float obs[3];
  p.reset({3, Split::train, -1}, obs);
  float a = 0.3f;
  StepResult r;
  int steps = 0;
  do {
    r = p.step(&a, obs);
    ++steps;
  } while (!r.done());
  EXPECT_EQ(steps, 200);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.outcome, Outcome::timeout);
}

TEST(Pendulum, SameSeedSameEpisodeOtherSeedOther) {
  auto rollout = [](std::uint64_t seed) {
    Pendulum p = make();
    float obs[3];
    p.reset({seed, Split::train, -1}, obs);
    std::vector<float> trace(obs, obs + 3);
    for (int t = 0; t < 50; ++t) {
      float a = std::sin(0.1f * t);
      p.step(&a, obs);
      trace.insert(trace.end(), obs, obs + 3);
    }
    return trace;
  };
  EXPECT_EQ(rollout(5), rollout(5));
  EXPECT_NE(rollout(5), rollout(6));
  for (float v : rollout(7)) EXPECT_TRUE(std::isfinite(v));
  // Reset draws theta in [-pi, pi) and theta_dot in [-1, 1): sin/cos on the unit circle.
  auto t = rollout(9);
  EXPECT_NEAR(t[0] * t[0] + t[1] * t[1], 1.0, 1e-6);
  EXPECT_LE(std::fabs(t[2]), 1.0);
}

TEST(Pendulum, LoadsThroughTheHostWithoutWarnings) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  testkit::FailOnWarningLog log;
  Context ctx;
  ctx.log = &log;
  auto env = r.create_as<Environment>(ComponentKind::environment,
                                      json::parse(R"({"name": "pendulum", "g": 9.81})"), ctx);
  EXPECT_EQ(env->spec().obs_shape, (std::vector<std::int64_t>{3}));
  EXPECT_EQ(env->spec().action_dim, 1);
  EXPECT_EQ(env->spec().max_episode_steps, 200);
  float obs[3];
  env->reset({0, Split::train, -1}, obs);
  float a = 0;
  EXPECT_TRUE(std::isfinite(env->step(&a, obs).reward));
}
