#include <gtest/gtest.h>

#include <algorithm>

#include "core/plugin_registry.h"
#include "host_fixture.h"
#include "priorlab/environment.h"

using namespace priorlab;

namespace {
const std::string kBad = std::string(PRIORLAB_TEST_PLUGIN_DIR) + "/bad";
const std::string kGood = std::string(PRIORLAB_TEST_PLUGIN_DIR) + "/good";

bool has_error(const PluginRegistry& r, const std::string& file_part, const std::string& text) {
  return std::any_of(r.errors().begin(), r.errors().end(), [&](const std::string& e) {
    return e.find(file_part) != std::string::npos && e.find(text) != std::string::npos &&
           e.find('\n') == std::string::npos;
  });
}
}  // namespace

TEST(PluginRegistry, LoadsTheBuildPluginsWithoutErrors) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  EXPECT_NE(r.find(ComponentKind::environment, "pendulum"), nullptr);
  EXPECT_NE(r.find(ComponentKind::agent, "random"), nullptr);
  const LoadedComponent* p = r.find(ComponentKind::environment, "pendulum");
  EXPECT_EQ(p->library, "env_classic");
  EXPECT_FALSE(p->library_version.empty());
}

TEST(PluginRegistry, EachBadLibraryGetsOneLineNamingItsFileAndTheRestLoads) {
  PluginRegistry r;
  r.load_directories({PRIORLAB_BUILD_PLUGIN_DIR, kBad});
  EXPECT_TRUE(has_error(r, "libbad_abi.so",
                        "plugin ABI version " + std::to_string(kAbiVersion + 998) + ", this host speaks " +
                            std::to_string(kAbiVersion)));
  EXPECT_TRUE(has_error(r, "libno_entry.so", "no priorlab_plugin entry point"));
  EXPECT_TRUE(has_error(r, "libthrowing_descriptor.so", "descriptor threw: descriptor exploded"));
  EXPECT_TRUE(has_error(r, "libbad_components.so", "environment 'pendulum' is already provided by"));
  EXPECT_TRUE(has_error(r, "libbad_components.so", "agent 'bad_schema'"));
  // The rest is there: the build's plugins, and the good component of the bad library.
  EXPECT_NE(r.find(ComponentKind::environment, "pendulum"), nullptr);
  EXPECT_EQ(r.find(ComponentKind::environment, "pendulum")->library, "env_classic");
  EXPECT_NE(r.find(ComponentKind::agent, "random"), nullptr);
  EXPECT_NE(r.find(ComponentKind::agent, "throws_on_create"), nullptr);
  EXPECT_EQ(r.find(ComponentKind::agent, "bad_schema"), nullptr);
}

TEST(PluginRegistry, AThrowingFactoryIsAUserErrorNamingTheFile) {
  PluginRegistry r;
  r.load_directories({kBad});
  Context ctx;
  try {
    r.create(ComponentKind::agent, "throws_on_create", ctx);
    FAIL() << "no exception";
  } catch (const UserError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("libbad_components.so"), std::string::npos) << what;
    EXPECT_NE(what.find("factory exploded"), std::string::npos) << what;
  }
}

TEST(PluginRegistry, MissingFolderAndUnknownComponentAreReported) {
  PluginRegistry missing;
  missing.load_directories({"/nonexistent/plugins"});
  EXPECT_TRUE(has_error(missing, "/nonexistent/plugins", "does not exist"));
  PluginRegistry r;
  testkit::load_build_plugins(r);
  std::vector<SchemaError> errors;
  r.resolve(ComponentKind::agent, "no_such_agent", &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].message.find("no agent named 'no_such_agent'"), std::string::npos);
  EXPECT_NE(errors[0].message.find("random"), std::string::npos);  // lists what is there
}

TEST(PluginRegistry, ResolveFillsDefaultsAndChecksTheSchema) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  std::vector<SchemaError> errors;
  ResolvedBlock b = r.resolve(ComponentKind::environment, json("pendulum"), &errors);
  EXPECT_TRUE(errors.empty());
  EXPECT_EQ(b.config["g"], 10.0);
  EXPECT_EQ(b.config["max_episode_steps"], 200);
  r.resolve(ComponentKind::environment, json::parse(R"({"name": "pendulum", "g": -1})"), &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].pointer, "/g");
}

// A property marked x-priorlab-keyed-when-set stays out of the resolved block (whose hash is a
// stage key) while it holds its default, and is kept once set otherwise: adding actor_critic's
// encoder_precision left the keys of every recorded run as they were.
TEST(PluginRegistry, AKeyedWhenSetPropertyIsLeftOutAtItsDefault) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  if (!r.find(ComponentKind::agent, "actor_critic")) GTEST_SKIP() << "built without the torch plugins";
  std::vector<SchemaError> errors;
  auto block = [&](const char* text) {
    return r.resolve(ComponentKind::agent, json::parse(text), &errors).config;
  };
  const json plain = block(R"({"name": "actor_critic"})");
  EXPECT_TRUE(plain.contains("gamma"));  // the other defaults are filled in
  EXPECT_FALSE(plain.contains("encoder_precision"));
  EXPECT_EQ(block(R"({"name": "actor_critic", "encoder_precision": "fp32"})"), plain);
  EXPECT_EQ(block(R"({"name": "actor_critic", "encoder_precision": "bf16"})")["encoder_precision"], "bf16");
  EXPECT_TRUE(errors.empty());
  const json prior = r.resolve(ComponentKind::prior, json::parse(R"({"name": "ensemble"})"), &errors).config;
  EXPECT_TRUE(prior.contains("members"));
  EXPECT_FALSE(prior.contains("encoder_precision"));
}

TEST(PluginRegistry, ObjectsKeepTheirLibraryLoaded) {
  std::shared_ptr<Environment> env;
  {
    PluginRegistry r;
    testkit::load_build_plugins(r);
    Context ctx;
    env = r.create_as<Environment>(ComponentKind::environment, "pendulum", ctx);
  }  // the registry and its handles are gone; the object's code must still be there
  std::vector<float> obs(3);
  env->reset({1, Split::train, -1}, obs.data());
  float a = 0.5f;
  StepResult s = env->step(&a, obs.data());
  EXPECT_LT(s.reward, 0.0);
  env.reset();
}

TEST(PluginRegistry, PluginPathFromTheEnvironment) {
  ::setenv("PRIORLAB_PLUGIN_PATH", (kGood + ":/also/missing").c_str(), 1);
  auto paths = PluginRegistry::default_search_paths();
  ::unsetenv("PRIORLAB_PLUGIN_PATH");
  ASSERT_GE(paths.size(), 2u);
  EXPECT_EQ(paths[paths.size() - 2], kGood);
  PluginRegistry r;
  r.load_directories(paths);
  EXPECT_NE(r.find(ComponentKind::agent, "test_agent"), nullptr);
}
