// Stages and their keys: shared stages appear once; keys follow the config that matters.
#include <gtest/gtest.h>

#include <fstream>

#include "host_fixture.h"
#include "plan.h"

using namespace priorlab;

namespace {
Plan plan_of(PluginRegistry& registry, const std::string& text, const std::filesystem::path& dir,
             const std::vector<std::string>& sets = {}) {
  std::string file = (dir / "m.json").string();
  std::ofstream(file) << text;
  std::vector<ManifestProblem> problems;
  Manifest m = load_manifest(file, sets, registry, &problems);
  for (const auto& p : problems) ADD_FAILURE() << p.line();
  return make_plan(m, (dir / "out").string());
}
int count(const Plan& p, StageKind k) {
  int n = 0;
  for (const auto& s : p.stages) n += s.kind == k;
  return n;
}
}  // namespace

TEST(Plan, ASeedSweepHasOneTrainAndEvalPerSeed) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  auto dir = testkit::scratch_dir("p");
  Plan p = plan_of(r, R"({"name": "t", "env": "pendulum", "train": {"agent": "random", "steps": 400},
                          "sweep": {"grid": {"seed": [0, 1, 2]}}})", dir);
  EXPECT_EQ(p.runs.size(), 3u);
  EXPECT_EQ(count(p, StageKind::train), 3);
  EXPECT_EQ(count(p, StageKind::eval), 3);
  for (const auto& s : p.stages) EXPECT_EQ(s.state, StageState::todo);
  // Run folders: readable label plus the train key.
  EXPECT_NE(p.run_dirs[1].find("/runs/seed=1-"), std::string::npos) << p.run_dirs[1];
}

TEST(Plan, KeysChangeWithTheConfigThatMattersOnly) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  auto dir = testkit::scratch_dir("p");
  const char* text = R"({"name": "t", "env": "pendulum", "train": {"agent": "random", "steps": 400}})";
  Plan a = plan_of(r, text, dir);
  Plan b = plan_of(r, text, dir);
  Plan steps = plan_of(r, text, dir, {"train.steps=800"});
  Plan eval = plan_of(r, text, dir, {"eval.episodes=3"});
  Plan threads = plan_of(r, text, dir, {"threads=2"});
  auto key = [](const Plan& p, StageKind k) {
    for (const auto& s : p.stages)
      if (s.kind == k) return s.key;
    return std::string();
  };
  EXPECT_EQ(key(a, StageKind::train), key(b, StageKind::train));
  EXPECT_NE(key(a, StageKind::train), key(steps, StageKind::train));
  EXPECT_EQ(key(a, StageKind::train), key(eval, StageKind::train));  // eval settings don't retrain
  EXPECT_NE(key(a, StageKind::eval), key(eval, StageKind::eval));
  EXPECT_EQ(key(a, StageKind::train), key(threads, StageKind::train));
}

TEST(Plan, DemosAndPriorAreSharedAcrossASeedSweep) {
  // Demonstrations and priors need components of their kinds; the good test plugin folder has
  // none, so this plans with the stage graph alone (make_plan does not create components).
  Manifest m;
  m.file = "x.json";
  m.document = {{"name", "shared"}};
  for (int seed = 0; seed < 3; ++seed) {
    RunSpec run;
    run.index = seed;
    run.label = "seed=" + std::to_string(seed);
    run.config = {{"seed", seed}, {"device", "cpu"}, {"env", {{"name", "left_turn"}}},
                  {"demos", {{"demonstrator", {{"name", "scripted"}}}, {"count", 40}}},
                  {"prior", {{"name", "ensemble"}}},
                  {"train", {{"agent", {{"name", "actor_critic"}}}, {"steps", 10}}},
                  {"eval", {{"episodes", 5}}}};
    m.runs.push_back(run);
  }
  auto dir = testkit::scratch_dir("p");
  Plan p = make_plan(m, (dir / "out").string());
  EXPECT_EQ(count(p, StageKind::demos), 1);
  EXPECT_EQ(count(p, StageKind::prior), 1);
  EXPECT_EQ(count(p, StageKind::train), 3);
  EXPECT_EQ(p.stages[0].kind, StageKind::demos);
  EXPECT_EQ(p.stages[0].runs.size(), 3u);
  EXPECT_EQ(p.stages[1].inputs, std::vector<int>{0});
  // Each train stage reads the demos and the prior.
  for (const auto& s : p.stages) {
    if (s.kind == StageKind::train) {
      EXPECT_EQ(s.inputs, (std::vector<int>{0, 1}));
    }
  }
}
