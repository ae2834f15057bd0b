// Manifests: every kind of mistake gets FILE:/json/pointer: reason, and nothing runs.
#include <gtest/gtest.h>

#include <fstream>

#include "experiment/manifest.h"
#include "host_fixture.h"

using namespace priorlab;

namespace {

class ManifestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testkit::scratch_dir("m");
    testkit::load_build_plugins(registry_);
  }
  std::string write(const std::string& name, const std::string& text) {
    std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::vector<ManifestProblem> problems_of(const std::string& text,
                                           const std::vector<std::string>& sets = {}) {
    std::string file = write("m.json", text);
    std::vector<ManifestProblem> problems;
    Manifest m = load_manifest(file, sets, registry_, &problems);
    if (!problems.empty()) {
      EXPECT_TRUE(m.runs.empty()) << "an invalid manifest must have no runs";
    }
    for (const auto& p : problems) {
      EXPECT_EQ(p.file, file);
      EXPECT_EQ(p.line().find('\n'), std::string::npos);
    }
    return problems;
  }
  // Exactly one problem, at this pointer, whose message contains this text.
  void expect_one(const std::string& text, const std::string& pointer, const std::string& message,
                  const std::vector<std::string>& sets = {}) {
    auto p = problems_of(text, sets);
    ASSERT_EQ(p.size(), 1u) << text;
    EXPECT_EQ(p[0].pointer, pointer) << p[0].line();
    EXPECT_NE(p[0].message.find(message), std::string::npos) << p[0].line();
  }
  std::filesystem::path dir_;
  PluginRegistry registry_;
};

const char* kGood = R"({"name": "t", "env": "pendulum", "train": {"agent": "random", "steps": 400}})";

}  // namespace

TEST_F(ManifestTest, AGoodManifestResolvesDefaultsAndLabels) {
  auto file = write("good.json", kGood);
  std::vector<ManifestProblem> problems;
  Manifest m = load_manifest(file, {}, registry_, &problems);
  ASSERT_TRUE(problems.empty());
  ASSERT_EQ(m.runs.size(), 1u);
  const json& c = m.runs[0].config;
  EXPECT_EQ(c["env"], json({{"name", "pendulum"}, {"g", 10.0}, {"max_episode_steps", 200}}));
  EXPECT_EQ(c["train"]["agent"], json({{"name", "random"}}));
  EXPECT_EQ(c["train"]["checkpoint_every"], 5000);
  EXPECT_EQ(c["eval"]["episodes"], 50);
  EXPECT_EQ(c["seed"], 0);
  EXPECT_EQ(c["method"], "random");
  EXPECT_EQ(c["task"], "pendulum");
}

TEST_F(ManifestTest, NotJson) { expect_one("{\"name\": \"t\",\n  oops}", "", "not valid JSON at line 2"); }
TEST_F(ManifestTest, MissingRequired) {
  expect_one(R"({"name": "t", "env": "pendulum"})", "", "missing required property 'train'");
}
TEST_F(ManifestTest, UnknownTopLevelKey) {
  expect_one(R"({"name": "t", "env": "pendulum", "train": {"agent": "random"}, "sed": 1})", "/sed",
             "unknown property 'sed' (did you mean 'seed'?)");
}
TEST_F(ManifestTest, WrongType) {
  expect_one(R"({"name": "t", "env": "pendulum", "train": {"agent": "random", "steps": "many"}})",
             "/train/steps", "expected integer, got string");
}
TEST_F(ManifestTest, OutOfRange) {
  expect_one(R"({"name": "t", "env": "pendulum", "train": {"agent": "random", "steps": 0}})", "/train/steps",
             "greater than or equal to 1");
}
TEST_F(ManifestTest, BadEnum) {
  expect_one(
      R"({"name": "t", "env": "pendulum", "train": {"agent": "random"}, "eval": {"split": "validation"}})",
      "/eval/split", "\"validation\" is not one of [\"train\",\"test\"]");
}
TEST_F(ManifestTest, BadName) {
  expect_one(R"({"name": "has space", "env": "pendulum", "train": {"agent": "random"}})", "/name", "pattern");
}
TEST_F(ManifestTest, UnknownComponent) {
  expect_one(R"({"name": "t", "env": "pendulum", "train": {"agent": "sac_typo"}})", "/train/agent",
             "no agent named 'sac_typo'");
}
TEST_F(ManifestTest, UnknownComponentInObjectForm) {
  expect_one(R"({"name": "t", "env": {"name": "nowhere"}, "train": {"agent": "random"}})", "/env/name",
             "no environment named 'nowhere'");
}
TEST_F(ManifestTest, ComponentConfigCheckedByThePluginSchema) {
  expect_one(R"({"name": "t", "env": {"name": "pendulum", "g": "strong"}, "train": {"agent": "random"}})",
             "/env/g", "expected number");
  expect_one(R"({"name": "t", "env": {"name": "pendulum", "gravity": 9.8}, "train": {"agent": "random"}})",
             "/env/gravity", "unknown property 'gravity'");
}
TEST_F(ManifestTest, ComponentBlockWithoutName) {
  expect_one(R"({"name": "t", "env": {"g": 9.8}, "train": {"agent": "random"}})", "/env",
             "missing required property 'name'");
}
TEST_F(ManifestTest, SweepValueIsCheckedPerRunAndNamesTheRun) {
  auto p = problems_of(R"({"name": "t", "env": "pendulum", "train": {"agent": "random"},
                           "sweep": {"grid": {"env.g": [9.8, -1]}}})");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].pointer, "/env/g");
  EXPECT_NE(p[0].message.find("(in run env.g=-1)"), std::string::npos) << p[0].line();
}
TEST_F(ManifestTest, SweepGridNeedsArrays) {
  expect_one(
      R"({"name": "t", "env": "pendulum", "train": {"agent": "random"}, "sweep": {"grid": {"seed": 3}}})",
      "/sweep/grid/seed", "expected array");
  expect_one(
      R"({"name": "t", "env": "pendulum", "train": {"agent": "random"}, "sweep": {"grid": {"seed": []}}})",
      "/sweep/grid/seed", "no fewer than 1");
}
TEST_F(ManifestTest, SweepPathThroughAScalar) {
  auto p = problems_of(R"({"name": "t", "env": "pendulum", "train": {"agent": "random"},
                           "sweep": {"list": [{"seed.x": 1}]}})");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].pointer, "/sweep");
}
TEST_F(ManifestTest, PriorWithoutDemos) {
  // The prior kind has no component loaded here, so both problems appear.
  auto p =
      problems_of(R"({"name": "t", "env": "pendulum", "train": {"agent": "random"}, "prior": "gaussian"})");
  ASSERT_GE(p.size(), 1u);
  bool found = false;
  for (const auto& x : p)
    found |= x.pointer == "/prior" && x.message.find("add a \"demos\" block") != std::string::npos;
  EXPECT_TRUE(found);
}
TEST_F(ManifestTest, ExtendsMissingFileAndCycle) {
  expect_one(R"({"extends": "nothere.json", "name": "t", "env": "pendulum", "train": {"agent": "random"}})",
             "/extends", "no such file");
  write("a.json", R"({"extends": "b.json"})");
  write("b.json", R"({"extends": "a.json"})");
  auto p = problems_of(R"({"extends": "a.json", "name": "t"})");
  ASSERT_FALSE(p.empty());
  EXPECT_EQ(p[0].pointer, "/extends");
  EXPECT_NE(p[0].message.find("cycle"), std::string::npos);
}
TEST_F(ManifestTest, BadSetOverride) {
  expect_one(kGood, "", "expected path=value", {"train.steps"});
  expect_one(kGood, "/train/steps", "expected integer", {"train.steps=lots"});
}
TEST_F(ManifestTest, MissingPluginPath) {
  expect_one(R"({"name": "t", "plugin_paths": ["nothere"], "env": "pendulum", "train": {"agent": "random"}})",
             "/plugin_paths", "does not exist");
}

TEST_F(ManifestTest, ExtendsMergesAndSetOverrides) {
  write(
      "base.json",
      R"({"name": "base", "env": {"name": "pendulum", "g": 9.0}, "train": {"agent": "random", "steps": 100}})");
  auto file =
      write("child.json", R"({"extends": "base.json", "name": "child", "env": {"max_episode_steps": 50}})");
  std::vector<ManifestProblem> problems;
  Manifest m = load_manifest(file, {"train.steps=2000", "seed=3"}, registry_, &problems);
  ASSERT_TRUE(problems.empty()) << problems[0].line();
  const json& c = m.runs[0].config;
  EXPECT_EQ(c["name"], "child");
  EXPECT_EQ(c["env"]["g"], 9.0);
  EXPECT_EQ(c["env"]["max_episode_steps"], 50);
  EXPECT_EQ(c["train"]["steps"], 2000);
  EXPECT_EQ(c["seed"], 3);
}

TEST_F(ManifestTest, PluginPathsLoadOutsidePlugins) {
  std::string text =
      R"({"name": "t", "plugin_paths": [")" + std::string(PRIORLAB_TEST_PLUGIN_DIR) +
      R"(/good"], "env": "pendulum", "train": {"agent": {"name": "test_agent", "fail_at_step": 5}}})";
  auto p = problems_of(text);
  EXPECT_TRUE(p.empty()) << (p.empty() ? "" : p[0].line());
}

TEST(Sweep, GridTimesListInStableOrder) {
  json sweep = json::parse(
      R"({"grid": {"seed": [0, 1], "train.agent.regulariser": ["value_penalty", "policy_constraint"]},
                                "list": [{"env.g": 9}, {"env.g": 10}]})");
  auto sets = expand_sweep(sweep);
  ASSERT_EQ(sets.size(), 8u);
  EXPECT_EQ(overrides_label(sets[0]), "env.g=9,seed=0,train.agent.regulariser=value_penalty");
  EXPECT_EQ(overrides_label(sets[7]), "env.g=10,seed=1,train.agent.regulariser=policy_constraint");
  EXPECT_EQ(expand_sweep(json::object()).size(), 1u);
}
