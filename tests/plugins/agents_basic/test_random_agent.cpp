#include <gtest/gtest.h>

#include "host_fixture.h"
#include "random_agent.h"

using namespace priorlab;

TEST(RandomAgent, ActionsInRangeZeroWhenDeterministicAndResumeExact) {
  EnvSpec spec;
  spec.action_dim = 2;
  Context ctx;
  ctx.seed = 3;
  ctx.env_spec = &spec;
  basic::RandomAgent a(json::object(), ctx), b(json::object(), ctx);
  float x[2], y[2];
  for (int i = 0; i < 100; ++i) {
    a.act(nullptr, ActMode::explore, x);
    for (float v : x) EXPECT_TRUE(v >= -1.0f && v <= 1.0f);
  }
  a.act(nullptr, ActMode::deterministic, x);
  EXPECT_EQ(x[0], 0.0f);
  EXPECT_EQ(x[1], 0.0f);
  EXPECT_TRUE(a.observe(Transition{}).empty());
  auto dir = testkit::scratch_dir("ckpt");
  a.save(dir.string());
  b.load(dir.string());
  for (int i = 0; i < 10; ++i) {
    a.act(nullptr, ActMode::explore, x);
    b.act(nullptr, ActMode::explore, y);
    EXPECT_EQ(x[0], y[0]);
    EXPECT_EQ(x[1], y[1]);
  }
  EXPECT_THROW(b.load((dir / "missing").string()), std::runtime_error);
}
