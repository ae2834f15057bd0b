// The priorlab executable end to end, as a user runs it: processes, signals, files on disk.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include "cli_process.h"
#include "core/json_util.h"
#include "core/schema.h"
#include "core/sha256.h"
#include "execution/runner.h"
#include "experiment/plan.h"
#include "host_fixture.h"
#include "priorlab/demo_file.h"
#include "records/checksums.h"
#include "records/ledger.h"
#include "records/records.h"

using namespace priorlab;
namespace fs = std::filesystem;

namespace {

using Result = testkit::CliResult;

Result run(const std::string& args) { return testkit::run_cli(args); }

// Whether the host finds the LibTorch plugins (actor_critic): the tests that need them skip
// without.
std::string last_line(std::string text) {
  while (!text.empty() && text.back() == '\n') text.pop_back();
  return text.substr(text.rfind('\n') + 1);
}

bool have_sumo_plugin() {
  json j = json::parse(run("plugins --json").output);
  for (const auto& c : j["components"])
    if (c["name"] == "left_turn") return true;
  return false;
}

bool have_torch_plugins() {
  json j = json::parse(run("plugins --json").output);
  for (const auto& c : j["components"])
    if (c["name"] == "actor_critic") return true;
  return false;
}

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  return testkit::spawn_cli(args, log);
}

int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

long metrics_rows(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  long n = -1;
  while (std::getline(in, line)) ++n;
  return std::max(0L, n);
}

std::string slurp(const fs::path& file) { return read_text_file(file.string()); }

void expect_valid(const std::string& schema_name, const fs::path& file) {
  Schema schema = Schema::from_json(
      read_json_file(std::string(PRIORLAB_TEST_SOURCE_DIR) + "/schemas/" + schema_name), schema_name);
  for (const auto& e : schema.validate(read_json_file(file.string())))
    ADD_FAILURE() << file << ":" << e.pointer << ": " << e.message << " (against " << schema_name << ")";
}

// Waits until a predicate holds (polling), at most `seconds`.
template <class F>
bool wait_for(F predicate, double seconds) {
  auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (predicate()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return predicate();
}

// Waits (at most 60 s) for the run folder of a runner started on `out` to satisfy `ready`; returns
// it, or an empty path when it never did.
template <class F>
fs::path wait_for_run(const fs::path& out, F ready) {
  fs::path run_dir;
  bool ok = wait_for(
      [&] {
        if (!fs::exists(out / "runs")) return false;
        for (const auto& e : fs::directory_iterator(out / "runs")) run_dir = e.path();
        return !run_dir.empty() && ready(run_dir);
      },
      60);
  return ok ? run_dir : fs::path();
}

fs::path only_run_dir(const fs::path& out) {
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(out / "runs")) dirs.push_back(e.path());
  EXPECT_EQ(dirs.size(), 1u);
  return dirs.empty() ? fs::path() : dirs[0];
}

// The one stage folder of a kind in an output folder (stages/KIND-KEY).
fs::path only_stage_dir(const fs::path& out, const std::string& kind) {
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(out / "stages"))
    if (e.path().filename().string().rfind(kind + "-", 0) == 0) dirs.push_back(e.path());
  EXPECT_EQ(dirs.size(), 1u) << kind;
  return dirs.empty() ? fs::path() : dirs[0];
}

class RunnerTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testkit::scratch_dir("run"); }
  std::string manifest(const std::string& name, const std::string& body) {
    std::string path = (dir_ / (name + ".json")).string();
    std::ofstream(path) << body;
    return path;
  }
  // A pendulum manifest whose agent is the slow test agent.
  std::string slow_manifest(int steps, int sleep_us, int checkpoint_every) {
    return manifest("slow", R"({"name": "slow", "plugin_paths": [")" + std::string(PRIORLAB_TEST_PLUGIN_DIR) +
                                R"(/good"], "env": "pendulum",
      "train": {"agent": {"name": "test_agent", "sleep_us": )" +
                                std::to_string(sleep_us) + R"(},
                "steps": )" + std::to_string(steps) +
                                R"(, "checkpoint_every": )" + std::to_string(checkpoint_every) + R"(},
      "eval": {"episodes": 2}})");
  }
  // Runs manifest m into out until its train stage has a checkpoint, then stops it with Ctrl-C;
  // the run's folder, or empty when no checkpoint came.
  fs::path interrupted_after_a_checkpoint(const std::string& m, const fs::path& out) {
    pid_t runner = spawn({"run", m, "--out", out.string()}, (dir_ / "int.log").string());
    const fs::path run_dir = wait_for_run(out, [](const fs::path& d) { return has_checkpoint(d.string()); });
    ::kill(runner, SIGINT);
    EXPECT_EQ(wait_exit(runner), 130);
    return run_dir;
  }
  fs::path dir_;
};

}  // namespace

// Without --jobs a sweep runs one one-thread job per core (the faster way through it on 2 cores,
// docs/agents.md, "A sweep on 2 cores") and a single run one job with every core; --jobs and a manifest's
// threads still rule.
TEST(Runner, ASweepDefaultsToOneOneThreadJobPerCore) {
  EXPECT_EQ(default_jobs(6, 2), 2);
  EXPECT_EQ(threads_per_job(0, default_jobs(6, 2), 2), 1);
  EXPECT_EQ(default_jobs(1, 2), 1);
  EXPECT_EQ(threads_per_job(0, default_jobs(1, 2), 2), 2);
  EXPECT_EQ(default_jobs(6, 16), 16);
  EXPECT_EQ(threads_per_job(4, default_jobs(6, 2), 2), 4) << "a manifest's threads";
  EXPECT_GE(default_jobs(2, 0), 1) << "0 cores: the machine's";
}

TEST_F(RunnerTest, QuickstartManifestValidatesAndPluginsAreListed) {
  Result v = run("validate " + std::string(PRIORLAB_TEST_SOURCE_DIR) + "/experiments/quickstart.json");
  EXPECT_EQ(v.code, 0) << v.output;
  Result p = run("plugins --json");
  ASSERT_EQ(p.code, 0) << p.output;
  json j = json::parse(p.output);
  bool pendulum = false, random = false;
  for (const auto& c : j["components"]) {
    pendulum |= c["kind"] == "environment" && c["name"] == "pendulum" && c["library"] == "env_classic";
    random |= c["kind"] == "agent" && c["name"] == "random";
    EXPECT_TRUE(c.contains("version"));
    EXPECT_TRUE(c["config_schema"].is_object());
  }
  EXPECT_TRUE(pendulum && random);
  EXPECT_TRUE(j["errors"].empty()) << j["errors"].dump();
}

TEST_F(RunnerTest, BenchUpdatePrintsTimesAndTheTuningItRanWith) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  ::setenv("PRIORLAB_ENCODER_BACKEND", "torch", 1);
  Result r = run(R"(bench update --agent actor_critic --agent-config '{"warmup_steps": 40}' --env pendulum )"
                 "--updates 4 --json");
  ASSERT_EQ(r.code, 0) << r.output;
  json out = json::parse(last_line(r.output));
  EXPECT_EQ(out["environment"]["PRIORLAB_ENCODER_BACKEND"], "torch");
  EXPECT_EQ(out["updates"], 4);
  EXPECT_GT(out["update_ms_min"].get<double>(), 0.0);
  EXPECT_LE(out["update_ms_min"].get<double>(), out["update_ms_median"].get<double>());
  EXPECT_LE(out["update_ms_min"].get<double>(), out["update_ms"].get<double>());
  // The variable is torch_common's: a value it does not know stops the bench with its name (on a
  // task whose observations are images, which only then go through the image encoder).
  if (!have_sumo_plugin()) return;
  ::setenv("PRIORLAB_ENCODER_BACKEND", "cudnn", 1);
  Result bad = run(
      R"(bench update --agent actor_critic --agent-config '{"warmup_steps": 40}' --env left_turn --updates 1)");
  ::unsetenv("PRIORLAB_ENCODER_BACKEND");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("PRIORLAB_ENCODER_BACKEND: 'cudnn'"), std::string::npos) << bad.output;
}

// A prior for the update bench is fitted with its block as given, on a little random driving.
TEST_F(RunnerTest, BenchUpdateFitsThePriorItIsGiven) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  Result r = run(
      R"(bench update --agent actor_critic --regulariser value_penalty --prior ensemble )"
      R"(--prior-config '{"members": 2, "epochs": 2}' --agent-config '{"warmup_steps": 40}' --env pendulum )"
      "--updates 2 --json");
  ASSERT_EQ(r.code, 0) << r.output;
  json out = json::parse(last_line(r.output));
  EXPECT_EQ(out["updates"], 2);
  Result bad = run(
      R"(bench update --agent actor_critic --prior ensemble --prior-config '{"members": 0}' --env pendulum)");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("members"), std::string::npos) << bad.output;
}

// The prior bench fits as the prior stage does, on random driving, and reports per unit of work
// the prior reports (the ensemble's members x epochs); the members side by side (--threads 2)
// fit the same frames. The ensemble's own quick-fit settings (x-priorlab-bench: 2 epochs) stand
// under what --prior-config says.
TEST_F(RunnerTest, BenchPriorTimesAFitPerEpochAndMember) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  for (int threads : {1, 2}) {
    Result r = run(
        R"(bench prior --prior-config '{"members": 2, "epochs": 1}' --env pendulum --frames 300 --length 100 )"
        "--threads " +
        std::to_string(threads) + " --json");
    ASSERT_EQ(r.code, 0) << r.output;
    json out = json::parse(last_line(r.output));
    EXPECT_EQ(out["member_epochs"], 2);
    EXPECT_EQ(out["threads"], threads);
    // 300 frames of 100-step episodes: 3 episodes, one held out.
    EXPECT_EQ(out["frames"].get<double>() + out["heldout_frames"].get<double>(), 300.0);
    EXPECT_GT(out["heldout_frames"].get<double>(), 0.0);
    EXPECT_GT(out["seconds_per_epoch_member"].get<double>(), 0.0);
    EXPECT_NEAR(out["seconds_per_epoch_member"].get<double>() * 2, out["fit_s"].get<double>(), 1e-9);
  }
  Result quick = run(R"(bench prior --prior-config '{"members": 1}' --env pendulum --frames 300 --json)");
  ASSERT_EQ(quick.code, 0) << quick.output;
  EXPECT_EQ(json::parse(last_line(quick.output))["member_epochs"], 2);  // its 2 epochs, 1 member
  Result bad =
      run(R"(bench prior --prior ensemble --prior-config '{"members": 0}' --env pendulum --frames 50)");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("members"), std::string::npos) << bad.output;
  Result unknown = run("bench prior --prior no_such_prior --env pendulum --frames 50");
  EXPECT_NE(unknown.code, 0);
  EXPECT_NE(unknown.output.find("no_such_prior"), std::string::npos) << unknown.output;
}

// The environment bench reports the traffic population and a reset's cost apart from a step's.
TEST_F(RunnerTest, BenchEnvReportsThePopulationAndResetsApart) {
  json j = json::parse(run("plugins --json").output);
  bool sumo = false;
  for (const auto& c : j["components"]) sumo |= c["name"] == "left_turn";
  if (!sumo) GTEST_SKIP() << "needs env_sumo";
  Result r = run("bench env --env left_turn --steps 1500 --json");
  ASSERT_EQ(r.code, 0) << r.output;
  json out = json::parse(r.output.substr(r.output.rfind('{')));
  for (const char* key : {"steps_per_s", "episode_step_us", "reset_ms", "sumo_step_us", "render_us",
                          "vehicles_mean", "vehicles_max"})
    ASSERT_TRUE(out.contains(key)) << key << " missing from " << out.dump();
  EXPECT_GT(out["episodes"].get<long>(), 0);
  EXPECT_GT(out["reset_ms"].get<double>(), 0.0);
  // A step of an episode costs at least SUMO's own step; resets make the average step dearer.
  EXPECT_GE(out["episode_step_us"].get<double>(), out["sumo_step_us"].get<double>());
  EXPECT_GE(out["step_us"].get<double>(), out["episode_step_us"].get<double>());
  // The reference population (docs/reference/paper.md, Measured traffic: about 19 vehicles, 20 at
  // most).
  EXPECT_GE(out["vehicles_mean"].get<double>(), 15.0);
  EXPECT_LE(out["vehicles_max"].get<double>(), 20.0);
}

TEST_F(RunnerTest, EveryShippedManifestValidates) {
  int checked = 0;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(PRIORLAB_TEST_SOURCE_DIR) / "experiments")) {
    std::string name = e.path().filename().string();
    auto ends_with = [&](const std::string& tail) {
      return name.size() > tail.size() && name.compare(name.size() - tail.size(), tail.size(), tail) == 0;
    };
    // Bases are checked through the manifests that extend them; a results-site layout is not a
    // manifest (Report.ABadLayoutIsNamedByItsPointer checks the paper's).
    if (e.path().extension() != ".json" || ends_with(".base.json") || ends_with(".layout.json")) continue;
    Result v = run("validate " + e.path().string());
    EXPECT_EQ(v.code, 0) << v.output;
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

TEST_F(RunnerTest, InvalidManifestExitsTwoWithPointerLines) {
  std::string m =
      manifest("bad", R"({"name": "bad", "env": "pendulum", "train": {"agent": "random", "steps": -5}})");
  Result r = run("validate " + m);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find(m + ":/train/steps: "), std::string::npos) << r.output;
  Result run_bad = run("run " + m + " --out " + (dir_ / "out").string());
  EXPECT_EQ(run_bad.code, 2);
  EXPECT_FALSE(fs::exists(dir_ / "out")) << "nothing may run from an invalid manifest";
  Result missing = run("run " + (dir_ / "nothere.json").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.output.find("nothere.json"), std::string::npos);
  Result bad_report = run("report " + (dir_ / "nothing").string());
  EXPECT_EQ(bad_report.code, 2);
}

TEST_F(RunnerTest, SweepRunsWritesTheRunFolderAndARerunIsCached) {
  std::string m = manifest("sweep", R"({"name": "sweep", "env": "pendulum",
    "train": {"agent": "random", "steps": 1000, "checkpoint_every": 400},
    "eval": {"episodes": 3}, "sweep": {"grid": {"seed": [0, 1]}}})");
  fs::path out = dir_ / "out";
  Result r = run("run " + m + " --out " + out.string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.output;
  int folders = 0;
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    ++folders;
    fs::path d = e.path();
    for (const char* f : {"config.json", "provenance.json", "metrics.csv", "eval.json", "log.txt"})
      EXPECT_TRUE(fs::exists(d / f)) << d / f;
    EXPECT_TRUE(fs::exists(d / "checkpoint" / "state.json"));
    expect_valid("provenance.schema.json", d / "provenance.json");
    expect_valid("eval.schema.json", d / "eval.json");
    json p = read_json_file((d / "provenance.json").string());
    EXPECT_EQ(p["status"], "complete");
    EXPECT_EQ(p["stages"]["train"]["status"], "complete");
    EXPECT_EQ(p["stages"]["eval"]["status"], "complete");
    EXPECT_TRUE(p["git"].contains("commit"));
    EXPECT_TRUE(p["git"].contains("dirty"));
    EXPECT_TRUE(p.contains("host"));
    EXPECT_TRUE(p["versions"].contains("priorlab"));
    EXPECT_TRUE(p["stages"]["train"]["plugins"].contains("environment/pendulum"));
    EXPECT_TRUE(p.contains("started") && p.contains("ended"));
    EXPECT_EQ(metrics_rows(d / "metrics.csv"), 5);  // 1000 steps of 200-step episodes
    json eval = read_json_file((d / "eval.json").string());
    EXPECT_EQ(eval["episodes"].size(), 3u);
    EXPECT_EQ(eval["aggregate"]["episodes"], 3);
    json config = read_json_file((d / "config.json").string());
    EXPECT_EQ(config["env"]["g"], 10.0);  // fully resolved
  }
  EXPECT_EQ(folders, 2);
  Result again = run("run " + m + " --out " + out.string());
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("4 cached"), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find("started"), std::string::npos) << again.output;
  Result plan = run("plan " + m + " --out " + out.string() + " --json");
  ASSERT_EQ(plan.code, 0);
  // Named: a range-for over json::parse(...)["stages"] would walk a destroyed temporary (ASan).
  const json plan_doc = json::parse(plan.output);
  for (const auto& s : plan_doc["stages"]) EXPECT_EQ(s["state"], "cached");
  // A changed eval setting re-evaluates without retraining.
  Result more = run("run " + m + " --out " + out.string() + " --set eval.episodes=4");
  ASSERT_EQ(more.code, 0) << more.output;
  EXPECT_NE(more.output.find("2 cached"), std::string::npos) << more.output;

  Result report = run("report " + out.string() + " --format csv --plots " + (dir_ / "plots").string());
  ASSERT_EQ(report.code, 0) << report.output;
  EXPECT_NE(report.output.find("pendulum,random,2,0,"), std::string::npos) << report.output;
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "curves_pendulum.png"));
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "curves_pendulum.svg"));
}

TEST_F(RunnerTest, DemosPriorTrainEvalWithTheValuePenaltyEndToEnd) {
  // The paper's pipeline on pendulum, shrunk: the scripted expert's demonstrations, a Gaussian
  // prior fitted on them, the actor-critic regularised towards it, and an evaluation that needs the
  // prior again.
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  std::string m = manifest("pipeline", R"({"name": "pipeline", "env": "pendulum",
    "demos": {"demonstrator": "pendulum_swing_up", "count": 2, "keep": "all"},
    "prior": {"name": "gaussian", "epochs": 2},
    "train": {"agent": {"name": "actor_critic", "regulariser": "value_penalty", "warmup_steps": 150},
              "steps": 400, "checkpoint_every": 200},
    "eval": {"episodes": 1}, "sweep": {"grid": {"seed": [0, 1]}}})");
  fs::path out = dir_ / "out";
  Result r = run("run " + m + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  int demos = 0, priors = 0;
  for (const auto& e : fs::directory_iterator(out / "stages")) {
    std::string name = e.path().filename().string();
    demos += name.rfind("demos-", 0) == 0;
    priors += name.rfind("prior-", 0) == 0;
  }
  EXPECT_EQ(demos, 1);  // shared by both seeds
  EXPECT_EQ(priors, 1);
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    json eval = read_json_file((e.path() / "eval.json").string());
    EXPECT_EQ(eval["episodes"].size(), 1u);
    EXPECT_EQ(eval["method"], "value_penalty");
    EXPECT_EQ(eval["task"], "pendulum_swing_up");
    // The training diagnostics: one update per step from step 150 (the 150th transition ends the
    // warm-up) to 399, averaged every 100: rows at the 100th and 200th update, steps 249 and 349.
    std::ifstream updates(e.path() / "updates.csv");
    std::string header, row;
    ASSERT_TRUE(std::getline(updates, header)) << e.path();
    for (const char* column :
         {"step,updates,wall_s,steps_per_s,update_s,prior_s,observe_s,act_s,env_s,other_s", "actor_loss",
          "kl", "policy_std", "q_loss", "q_mean", "v_loss"})
      EXPECT_NE(header.find(column), std::string::npos) << column << " not in " << header;
    int rows = 0;
    while (std::getline(updates, row)) {
      ++rows;
      EXPECT_EQ(row.substr(0, row.find(',')), rows == 1 ? "249" : "349") << row;
      // The time split: every part there, the agent's inside its observe(), the loop's inside the
      // row's wall time (other_s is what is left), and the updates most of it.
      std::vector<double> t;
      std::stringstream fields(row);
      std::string f;
      for (int i = 0; i < 10 && std::getline(fields, f, ','); ++i) {
        ASSERT_FALSE(f.empty()) << "column " << i << " of " << row;
        t.push_back(std::stod(f));
      }
      ASSERT_EQ(t.size(), 10u);
      const double wall = t[2], update = t[4], prior = t[5], observe = t[6], act = t[7], env = t[8];
      EXPECT_GT(update, 0) << row;
      EXPECT_GT(prior, 0) << row;  // the cached prior: one query per stored state
      EXPECT_LE(update + prior, observe * (1 + 1e-9)) << row;
      EXPECT_GT(act, 0) << row;
      EXPECT_GT(env, 0) << row;
      EXPECT_NEAR(t[9], wall - observe - act - env, 1e-9 + 1e-6 * wall) << row;
      EXPECT_GE(t[9], 0) << row;
      EXPECT_GT(update, 0.5 * wall) << row;  // 100 updates of three networks against 100 pendulum steps
    }
    EXPECT_EQ(rows, 2);
  }
  // The prior and the demonstrations changed on disk: whatever reads them again (here `env
  // render`, which assembles the run's agent as its stages do) refuses them, naming the file.
  const fs::path run_dir = fs::directory_iterator(out / "runs")->path();
  auto render = [&] {
    return run("env render --env pendulum --policy agent:" + run_dir.string() + " --out " +
               (dir_ / "frames").string());
  };
  EXPECT_EQ(last_line(render().output),
            "priorlab: environment 'pendulum' has no picture to render");  // loaded fine
  for (const auto& e : fs::directory_iterator(out / "stages")) {
    const fs::path file = e.path().filename().string().rfind("prior-", 0) == 0
                              ? e.path() / "prior" / "prior.json"
                              : e.path() / "demos.h5";
    const std::string good = slurp(file);
    std::ofstream(file, std::ios::binary) << good.substr(0, good.size() - 1);
    Result r = render();
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(last_line(r.output).rfind("priorlab: " + file.string() + ": ", 0), 0u) << r.output;
    EXPECT_NE(r.output.find("(truncated or changed)"), std::string::npos) << r.output;
    std::ofstream(file, std::ios::binary) << good;
  }
}

// The train stage keeps the policy with the best training return (docs/reference/paper.md, Best
// training return: once more than 20 episodes have finished, the mean return of the last 20, ties
// to the later one), computed here by hand from metrics.csv; eval tests the policy asked for and
// says which in eval.json.
TEST_F(RunnerTest, BestReturnPolicyIsKeptAndEvalTestsTheOneAskedFor) {
  // Random actions on pendulum: 200-step episodes whose returns wander, so the best 20-episode
  // window falls before the end (checked below).
  for (const std::string policy : {"best", "final"}) {
    std::string m = manifest("best_" + policy, R"({"name": "best", "env": "pendulum", "threads": 1,
      "train": {"agent": "random", "steps": 9000}, "eval": {"episodes": 1, "deterministic": false, "policy": ")" +
                                                   policy + R"("}})");
    fs::path out = dir_ / ("best_" + policy);
    Result r = run("run " + m + " --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    fs::path run_dir = only_run_dir(out);
    // By hand: the last window of 20 returns with the largest mean, after episode 20.
    std::ifstream csv(run_dir / "metrics.csv");
    std::string line;
    std::getline(csv, line);
    std::vector<std::pair<long, double>> rows;  // (step, return)
    while (std::getline(csv, line)) {
      std::stringstream f(line);
      std::string step, episode, ret;
      std::getline(f, step, ',');
      std::getline(f, episode, ',');
      std::getline(f, ret, ',');
      rows.push_back({std::stol(step), std::stod(ret)});
    }
    ASSERT_EQ(rows.size(), 45u);
    double best = -1e300;
    long best_step = -1, best_episode = -1;
    for (std::size_t e = 20; e < rows.size(); ++e) {  // e + 1 = episodes finished > 20
      double sum = 0;
      for (std::size_t k = e - 19; k <= e; ++k) sum += rows[k].second;
      if (sum / 20 >= best)
        best = sum / 20, best_step = rows[e].first, best_episode = static_cast<long>(e + 1);
    }
    json saved = read_json_file((run_dir / "best" / "best.json").string());
    EXPECT_EQ(saved["step"].get<long>(), best_step);
    EXPECT_EQ(saved["episode"].get<long>(), best_episode);
    EXPECT_NEAR(saved["score"].get<double>(), best, 1e-9);
    EXPECT_LT(best_step, 9000) << "the best window should not be the last one on this seed";
    EXPECT_TRUE(fs::exists(run_dir / "best" / "agent"));
    json eval = read_json_file((run_dir / "eval.json").string());
    EXPECT_EQ(eval["policy"], policy);
    EXPECT_EQ(eval["policy_step"].get<long>(), policy == "best" ? best_step : 9000L);
    expect_valid("eval.schema.json", run_dir / "eval.json");
  }
}

// eval.videos: the first N test episodes as MP4 in videos/, named in eval.json, linked by the
// report; the stage key and the numbers are those of a run without videos.
TEST_F(RunnerTest, EvalVideosRecordTheFirstTestEpisodes) {
  if (!have_sumo_plugin()) GTEST_SKIP() << "needs the SUMO plugin";
  auto manifest_with = [&](const std::string& name, int videos) {
    return manifest(name, R"({"name": ")" + name + R"(", "env": "left_turn",
      "train": {"agent": "random", "steps": 30, "checkpoint_every": 30},
      "eval": {"episodes": 3, "videos": )" +
                              std::to_string(videos) + "}}");
  };
  fs::path out = dir_ / "out", plain = dir_ / "plain";
  Result r = run("run " + manifest_with("videos", 2) + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_EQ(run("run " + manifest_with("plain", 0) + " --out " + plain.string()).code, 0);
  fs::path run_dir = fs::directory_iterator(out / "runs")->path();
  json eval = read_json_file((run_dir / "eval.json").string());
  ASSERT_EQ(eval["episodes"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const json& e = eval["episodes"][i];
    if (i >= 2) {
      EXPECT_FALSE(e.contains("video"));
      continue;
    }
    ASSERT_TRUE(e.contains("video")) << e.dump();
    fs::path file = run_dir / e["video"].get<std::string>();
    EXPECT_EQ(e["video"], "videos/episode_0" + std::to_string(i) + "_flow_0" + std::to_string(i) + ".mp4");
    ASSERT_TRUE(fs::exists(file));
    // An MP4 (ISO base media: "ftyp" at byte 4), a frame per step and one for the reset.
    std::ifstream in(file, std::ios::binary);
    char head[8];
    in.read(head, 8);
    EXPECT_EQ(std::string(head + 4, 4), "ftyp");
    EXPECT_GT(fs::file_size(file), 1000u * (e["length"].get<std::uintmax_t>() + 1) / 10);
  }
  EXPECT_FALSE(fs::exists(run_dir / "videos" / "episode_02_flow_02.mp4"));
  // The same numbers and key as without videos.
  json plain_eval = read_json_file((fs::directory_iterator(plain / "runs")->path() / "eval.json").string());
  EXPECT_EQ(eval["key"], plain_eval["key"]);
  EXPECT_EQ(eval["aggregate"], plain_eval["aggregate"]);
  Result report = run("report " + out.string() + " --format markdown");
  ASSERT_EQ(report.code, 0) << report.output;
  EXPECT_NE(report.output.find("Test videos"), std::string::npos) << report.output;
  EXPECT_NE(report.output.find((run_dir / "videos" / "episode_01_flow_01.mp4").string()), std::string::npos)
      << report.output;
}

TEST_F(RunnerTest, SameSeedSameMetricsByteForByteOtherSeedDiffers) {
  std::string m = manifest("det", R"({"name": "det", "env": "pendulum", "threads": 1,
    "train": {"agent": "random", "steps": 2000}, "eval": {"episodes": 0}})");
  ASSERT_EQ(run("run " + m + " --out " + (dir_ / "a").string()).code, 0);
  ASSERT_EQ(run("run " + m + " --out " + (dir_ / "b").string()).code, 0);
  ASSERT_EQ(run("run " + m + " --out " + (dir_ / "c").string() + " --set seed=1").code, 0);
  std::string a = slurp(only_run_dir(dir_ / "a") / "metrics.csv");
  EXPECT_EQ(a, slurp(only_run_dir(dir_ / "b") / "metrics.csv"));
  EXPECT_NE(a, slurp(only_run_dir(dir_ / "c") / "metrics.csv"));
  EXPECT_EQ(metrics_rows(only_run_dir(dir_ / "a") / "metrics.csv"), 10);
}

TEST_F(RunnerTest, SigkillOfATrainStageLosesNoFinishedEpisodeAndResumesExactly) {
  // 3000 steps at ~0.4 ms: about 1.2 s of training; checkpoints every other episode.
  std::string m = slow_manifest(3000, 400, 400);
  ASSERT_EQ(run("run " + m + " --out " + (dir_ / "reference").string()).code, 0);
  std::string reference = slurp(only_run_dir(dir_ / "reference") / "metrics.csv");

  fs::path out = dir_ / "killed";
  pid_t runner = spawn({"run", m, "--out", out.string()}, (dir_ / "killed.log").string());
  const fs::path run_dir = wait_for_run(out, [](const fs::path& d) {
    return metrics_rows(d / "metrics.csv") >= 5 && has_checkpoint(d.string());
  });
  ASSERT_FALSE(run_dir.empty());
  json p = read_json_file((run_dir / "provenance.json").string());
  pid_t stage = p["stages"]["train"]["pid"].get<int>();
  ASSERT_EQ(::kill(stage, SIGKILL), 0);
  long rows_at_kill = metrics_rows(run_dir / "metrics.csv");
  EXPECT_EQ(wait_exit(runner), 1);  // the runner records the failure and exits non-zero
  EXPECT_GE(metrics_rows(run_dir / "metrics.csv"), rows_at_kill) << "finished episodes were lost";
  p = read_json_file((run_dir / "provenance.json").string());
  EXPECT_EQ(p["stages"]["train"]["status"], "failed");
  EXPECT_NE(p["stages"]["train"]["error"].get<std::string>().find("signal 9"), std::string::npos);
  ASSERT_LT(rows_at_kill, 15) << "the stage finished before it was killed: slow it down";

  Result resumed = run("run " + m + " --out " + out.string());
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resuming"), std::string::npos) << resumed.output;
  EXPECT_EQ(slurp(run_dir / "metrics.csv"), reference);
}

// A prior fit killed half-way keeps its finished members: the rerun loads them instead of
// fitting them again, and the prior and its learning curves come out byte for byte as an
// uninterrupted fit's. A member whose record says it was fitted from other inputs is fitted again.
TEST_F(RunnerTest, SigkillOfAPriorFitKeepsItsFinishedMembersAndResumesExactly) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  // Four members, two at a time on two threads, about a second each.
  std::string m = manifest("prior_kill", R"({"name": "prior_kill", "env": "pendulum",
    "demos": {"demonstrator": "pendulum_swing_up", "count": 2, "keep": "all"},
    "prior": {"name": "ensemble", "members": 4, "epochs": 120, "heldout_fraction": 0.5},
    "train": {"agent": "bc", "steps": 1}, "eval": {"episodes": 1}})");
  const std::string flags = " --ledger none --jobs 1 --cores 2 -q";
  ASSERT_EQ(run("run " + m + " --out " + (dir_ / "reference").string() + flags).code, 0);
  const fs::path reference = only_stage_dir(dir_ / "reference", "prior");
  EXPECT_FALSE(fs::exists(reference / "members")) << "a finished fit keeps no member records";

  fs::path out = dir_ / "killed";
  pid_t runner =
      spawn({"run", m, "--out", out.string(), "--ledger", "none", "--jobs", "1", "--cores", "2", "-q"},
            (dir_ / "killed.log").string());
  fs::path stage;
  ASSERT_TRUE(wait_for(
      [&] {
        if (!fs::exists(out / "stages")) return false;
        for (const auto& e : fs::directory_iterator(out / "stages"))
          if (e.path().filename().string().rfind("prior-", 0) == 0) stage = e.path();
        return !stage.empty() && fs::exists(stage / "members" / "member_0.json") &&
               fs::exists(stage / "members" / "member_1.json");
      },
      120));
  json p = read_json_file((stage / "provenance.json").string());
  ASSERT_EQ(::kill(p["stages"]["prior"]["pid"].get<int>(), SIGKILL), 0);
  EXPECT_EQ(wait_exit(runner), 1);
  ASSERT_FALSE(fs::exists(stage / "prior" / "prior.json")) << "the fit finished before it was killed";
  int kept = 0;
  for (int i = 0; i < 4; ++i)
    kept += fs::exists(stage / "members" / ("member_" + std::to_string(i) + ".json"));
  ASSERT_GE(kept, 2);
  ASSERT_LT(kept, 4) << "every member finished before the kill: slow the fit down";
  // Member 1's record claims another seed: it must be fitted again, not loaded.
  {
    const fs::path record = stage / "members" / "member_1.json";
    json r = read_json_file(record.string());
    r["inputs"]["seed"] = r["inputs"]["seed"].get<std::uint64_t>() + 1;
    std::ofstream(record) << r.dump();
  }

  Result resumed = run("run " + m + " --out " + out.string() + flags);
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  const std::string log = slurp(stage / "log.txt");
  EXPECT_NE(log.find("member 1/4: fitted before this fit was interrupted, loaded from members/member_0.pt"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("member 2/4: fitted again: "), std::string::npos) << log;
  for (const auto& e : fs::directory_iterator(reference / "prior")) {
    if (e.path().extension() != ".pt") continue;
    EXPECT_EQ(slurp(stage / "prior" / e.path().filename()), slurp(e.path())) << e.path().filename();
  }
  EXPECT_EQ(slurp(stage / "prior_metrics.csv"), slurp(reference / "prior_metrics.csv"));
  EXPECT_FALSE(fs::exists(stage / "members"));
  for (const auto& e : fs::directory_iterator(stage))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path() << " left behind";
}

TEST_F(RunnerTest, CtrlCCheckpointsStopsCleanlyAndResumes) {
  std::string m = slow_manifest(3000, 400, 100000);  // no periodic checkpoint: only Ctrl-C's
  ASSERT_EQ(run("run " + m + " --out " + (dir_ / "reference").string()).code, 0);
  std::string reference = slurp(only_run_dir(dir_ / "reference") / "metrics.csv");
  fs::path out = dir_ / "interrupted";
  pid_t runner = spawn({"run", m, "--out", out.string()}, (dir_ / "int.log").string());
  const fs::path run_dir =
      wait_for_run(out, [](const fs::path& d) { return metrics_rows(d / "metrics.csv") >= 2; });
  ASSERT_FALSE(run_dir.empty());
  ::kill(runner, SIGINT);
  EXPECT_EQ(wait_exit(runner), 130);
  json p = read_json_file((run_dir / "provenance.json").string());
  EXPECT_EQ(p["stages"]["train"]["status"], "interrupted");
  ASSERT_TRUE(has_checkpoint(run_dir.string()));
  json state = read_json_file((run_dir / "checkpoint" / "state.json").string());
  EXPECT_EQ(state["episode"].get<long>(), metrics_rows(run_dir / "metrics.csv"));
  ASSERT_LT(state["episode"].get<long>(), 15);
  Result resumed = run("run " + m + " --out " + out.string());
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(slurp(run_dir / "metrics.csv"), reference);
}

TEST_F(RunnerTest, AFailedRunIsRecordedWithItsLogAndTheOthersFinish) {
  std::string m =
      manifest("fail", R"({"name": "fail", "plugin_paths": [")" + std::string(PRIORLAB_TEST_PLUGIN_DIR) +
                           R"(/good"], "env": "pendulum",
    "train": {"agent": {"name": "test_agent"}, "steps": 600}, "eval": {"episodes": 1},
    "sweep": {"list": [{"train.agent.fail_at_step": 300}, {"train.agent.fail_at_step": 0},
                       {"train.agent.fail_at_step": 250, "train.agent.how": "abort"}]}})");
  fs::path out = dir_ / "out";
  Result r = run("run " + m + " --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("FAILED train train.agent.fail_at_step=300"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skipped eval"), std::string::npos) << r.output;
  int complete = 0, failed = 0;
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    json p = read_json_file((e.path() / "provenance.json").string());
    if (p["status"] == "complete") {
      ++complete;
      EXPECT_TRUE(fs::exists(e.path() / "eval.json"));
    } else {
      ++failed;
      EXPECT_EQ(p["status"], "failed");
      std::string error = p["stages"]["train"]["error"].get<std::string>();
      std::string log = slurp(e.path() / "log.txt");
      if (error.find("signal") != std::string::npos) {
        EXPECT_NE(error.find("signal 6"), std::string::npos) << error;  // abort
      } else {
        EXPECT_NE(error.find("failed at step 300"), std::string::npos) << error;
        EXPECT_NE(log.find("failed at step 300"), std::string::npos) << log;
      }
    }
  }
  EXPECT_EQ(complete, 1);
  EXPECT_EQ(failed, 2);
}

// The results ledger: finished runs recorded compactly, treated as done by plan and run on a
// fresh machine (a new output folder); a run that is not recorded regenerates the demonstrations
// and the prior, which must match the ledger's content hashes; the report reads the ledger.
TEST_F(RunnerTest, LedgerRecordsAreDoneElsewhereAndRegeneratedInputsMatchTheirHashes) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  std::string m = manifest("ledgered", R"({"name": "ledgered", "env": "pendulum", "ledger": "results",
    "demos": {"demonstrator": "pendulum_swing_up", "count": 2, "keep": "all"},
    "prior": {"name": "ensemble", "members": 2, "epochs": 2},
    "train": {"agent": {"name": "actor_critic", "regulariser": "value_penalty", "warmup_steps": 100},
              "steps": 250, "checkpoint_every": 200},
    "eval": {"episodes": 1}, "sweep": {"grid": {"seed": [0, 1]}}})");
  fs::path out = dir_ / "out", ledger = dir_ / "results";
  Result r = run("run " + m + " --out " + out.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run("ledger add " + out.string() + " " + ledger.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("2 run(s) recorded"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2 demos/prior record(s)"), std::string::npos) << r.output;
  // The demonstrations' record keeps each episode's length (the results page sets the agents'
  // durations against the expert's), as the file has them.
  {
    const fs::path demos_dir = only_stage_dir(out, "demos");
    const json record = read_json_file((ledger / "stages" / demos_dir.filename() / "record.json").string());
    DemoReader reader((demos_dir / "demos.h5").string());
    ASSERT_EQ(record.value("episodes", json::array()).size(), 2u) << record.dump();
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(record["episodes"][i]["length"].get<long>(), reader.episode_header(i).length);
      EXPECT_GT(record["episodes"][i]["length"].get<long>(), 0);
    }
  }
  // Compact: the records, not the checkpoints, replay or demonstrations; and the fitted prior's
  // files, carried beside its record, as the stage wrote them.
  std::uintmax_t bytes = 0;
  int carried = 0;
  for (auto it = fs::recursive_directory_iterator(ledger); it != fs::recursive_directory_iterator(); ++it) {
    if (!it->is_regular_file()) continue;
    const std::string rel = fs::relative(it->path(), ledger).generic_string();
    if (rel.rfind("stages/prior-", 0) == 0 && rel.find("/prior/") != std::string::npos) {
      ++carried;
      const std::string stage = rel.substr(0, rel.find("/prior/"));
      const fs::path fitted = only_stage_dir(out, "prior") / fs::relative(it->path(), ledger / stage);
      EXPECT_EQ(slurp(it->path()), slurp(fitted)) << rel;
      continue;
    }
    bytes += it->file_size();
    std::string name = it->path().filename().string();
    EXPECT_TRUE(name.size() > 5 && (name.substr(name.size() - 5) == ".json" ||
                                    name.substr(name.size() - 4) == ".csv" || name == kDynamicsFile))
        << it->path();
  }
  EXPECT_LT(bytes, 64u * 1024u);
  EXPECT_GE(carried, 3) << "the prior's members and prior.json";
  // Recording again changes nothing.
  r = run("ledger add " + out.string() + " " + ledger.string());
  EXPECT_NE(r.output.find("0 run(s) recorded, 2 already there"), std::string::npos) << r.output;

  // A fresh machine: no output folder; the manifest's ledger makes every stage recorded.
  fs::path fresh = dir_ / "fresh";
  r = run("plan " + m + " --out " + fresh.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const json recorded_plan = json::parse(r.output);
  for (const auto& s : recorded_plan["stages"]) EXPECT_EQ(s["state"], "recorded") << s.dump();
  r = run("run " + m + " --out " + fresh.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(fs::exists(fresh / "stages")) << "nothing may run";
  EXPECT_FALSE(fs::exists(fresh / "runs"));
  // The report from the ledger is the report from the run folders.
  EXPECT_EQ(run("report " + ledger.string() + " --format csv").output,
            run("report " + out.string() + " --format csv").output);

  // A third seed is not recorded: the demonstrations are regenerated, byte for byte, and the
  // prior is read from the ledger's carried copy, not fitted again.
  r = run("run " + m + " --out " + fresh.string() + " -q --set 'sweep.grid.seed=[0,1,2]'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(fresh / "stages"));
  int demos_there = 0, priors_there = 0;
  for (const auto& e : fs::directory_iterator(fresh / "stages")) {
    demos_there += e.path().filename().string().rfind("demos-", 0) == 0;
    priors_there += e.path().filename().string().rfind("prior-", 0) == 0;
  }
  EXPECT_EQ(demos_there, 1);
  EXPECT_EQ(priors_there, 0) << "the carried prior was fitted again";
  int runs_there = 0;
  for (const auto& e : fs::directory_iterator(fresh / "runs")) runs_there += e.is_directory();
  EXPECT_EQ(runs_there, 1);  // only seed 2 ran
  fs::path prior_record;
  for (const auto& e : fs::directory_iterator(ledger / "stages"))
    if (e.path().filename().string().rfind("prior-", 0) == 0) prior_record = e.path();
  ASSERT_FALSE(prior_record.empty());
  EXPECT_NE(slurp(only_run_dir(fresh) / "stage-train.json").find(prior_record.string()), std::string::npos)
      << "seed 2 did not read the ledger's prior";
  // Its record goes into the ledger beside the others, reading the same prior.
  r = run("ledger add " + fresh.string() + " " + ledger.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 run(s) recorded"), std::string::npos) << r.output;

  // Another machine's prior (another kernel class: other last bits under the same key), carried:
  // a fresh folder on this machine trains a new seed on it, which a refit here would not match,
  // and the ledger accepts the run.
  {
    json doc = read_json_file((prior_record / "prior" / "prior.json").string());
    doc["fitted_on"] = "another kernel class";  // content the load ignores, the hash does not
    write_json_file((prior_record / "prior" / "prior.json").string(), doc);
    json rec = read_json_file((prior_record / "record.json").string());
    rec["content_sha256"] = stage_content_hash(StageKind::prior, prior_record.string());
    write_json_file((prior_record / "record.json").string(), rec);
    write_checksums(prior_record.string());
  }
  const fs::path elsewhere = dir_ / "elsewhere";
  r = run("run " + m + " --out " + elsewhere.string() + " -q --set 'sweep.grid.seed=[4]'");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run("ledger add " + elsewhere.string() + " " + ledger.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 run(s) recorded"), std::string::npos) << r.output;
  // A carried file changed on disk is refused before any stage reads it, naming the file.
  {
    const fs::path member = prior_record / "prior" / "prior.json";
    const std::string text = slurp(member);
    std::string damaged = text;
    const auto digit = damaged.find_first_of("0123456789");
    damaged[digit] = damaged[digit] == '1' ? '2' : '1';
    std::ofstream(member, std::ios::binary) << damaged;
    r = run("run " + m + " --out " + (dir_ / "damaged").string() + " -q --set 'sweep.grid.seed=[5]'");
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(last_line(r.output),
              "priorlab: " + member.string() +
                  ": content differs from its SHA-256 in checksums.json "
                  "(the file or the list is corrupt or was changed); the ledger's carried prior is corrupt");
    EXPECT_FALSE(fs::exists(dir_ / "damaged" / "runs")) << "a stage ran";
    std::ofstream(member, std::ios::binary) << text;
  }

  // A record of a prior made before priors were carried (no files) and a different hash (another
  // machine's): the prior is fitted again here, fails the check, and the runs that would read it
  // do not start.
  fs::remove_all(prior_record / "prior");
  fs::remove(prior_record / "stage-prior.json");
  {
    json rec = read_json_file((prior_record / "record.json").string());
    rec["content_sha256"] = std::string(64, '0');
    write_json_file((prior_record / "record.json").string(), rec);
    write_checksums(prior_record.string());  // another machine's ledger, not a damaged one
  }
  r = run("run " + m + " --out " + (dir_ / "other").string() + " --set 'sweep.grid.seed=[3]'");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("regenerated output has SHA-256"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skipped train seed=3"), std::string::npos) << r.output;
  // The ledger also refuses to record runs trained on a different prior than its own.
  r = run("ledger add " + out.string() + " " + ledger.string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("trained on different inputs"), std::string::npos) << r.output;
  // A record changed on disk (one digit of a test result) is refused by the report, naming it.
  for (const auto& e : fs::directory_iterator(ledger / "runs")) {
    const fs::path eval = e.path() / "eval.json";
    std::string text = slurp(eval);
    const auto digit = text.find_first_of("0123456789");
    text[digit] = text[digit] == '1' ? '2' : '1';
    std::ofstream(eval, std::ios::binary) << text;
    r = run("report " + ledger.string());
    EXPECT_NE(r.code, 0) << r.output;
    EXPECT_EQ(last_line(r.output),
              "priorlab: " + eval.string() +
                  ": content differs from its SHA-256 in checksums.json (the file or the list is "
                  "corrupt or was changed); the run record is corrupt");
    break;
  }
}

// Demonstrations of format 1 (no rewards) recorded in a ledger, regenerated as format 2: their
// file's SHA-256 differs, so the regeneration is refused until `ledger migrate --demos` gives the
// record its episodes' digest from the format 1 file; then the same episodes pass, and a record's
// digest is the same whichever format the file it was taken from.
TEST_F(RunnerTest, FormatTwoDemonstrationsRegenerateAFormatOneRecordByTheirEpisodes) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0)
    FAIL() << "Debian python3-h5py missing: run tools/bootstrap";
  std::string m = manifest("formats", R"({"name": "formats", "env": "pendulum", "ledger": "results",
    "demos": {"demonstrator": "pendulum_swing_up", "count": 2, "keep": "all"},
    "prior": {"name": "ensemble", "members": 2, "epochs": 2},
    "train": {"agent": {"name": "actor_critic", "regulariser": "value_penalty", "warmup_steps": 50},
              "steps": 60, "checkpoint_every": 60},
    "eval": {"episodes": 1}, "sweep": {"grid": {"seed": [0, 1]}}})");
  fs::path out = dir_ / "out", ledger = dir_ / "results";
  Result r = run("run " + m + " --out " + out.string() + " -q --set 'sweep.grid.seed=[0]'");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run("ledger add " + out.string() + " " + ledger.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path demos_dir = only_stage_dir(out, "demos");
  const fs::path record_dir = ledger / "stages" / demos_dir.filename();
  const std::string format2 = (demos_dir / "demos.h5").string();
  {
    DemoReader reader(format2);
    EXPECT_EQ(reader.info().format_version, kDemoFormatVersion);
    EXPECT_FALSE(reader.episode(0).rewards_recomputed);
  }
  json record = read_json_file((record_dir / "record.json").string());
  ASSERT_TRUE(record.contains("episodes_sha256")) << record.dump();
  EXPECT_EQ(record["episodes_sha256"], demos_episodes_sha256(format2));
  // The file as format 1 held it, and the record a build of then made from it.
  const std::string format1 = (dir_ / "format1.h5").string();
  fs::copy_file(format2, format1);
  const std::string script = (dir_ / "downgrade.py").string();
  std::ofstream(script) << R"(import sys, h5py
f = h5py.File(sys.argv[1], 'r+')
for name in f['data']:
    del f['data'][name]['rewards']
    del f['data'][name]['dones']
f['data'].attrs['format_version'] = 1
)";
  ASSERT_EQ(std::system(("/usr/bin/python3 '" + script + "' '" + format1 + "'").c_str()), 0);
  EXPECT_EQ(demos_episodes_sha256(format1), record["episodes_sha256"]) << "the digest saw the format";
  record.erase("episodes_sha256");
  record["content_sha256"] = sha256_file(format1);
  write_json_file((record_dir / "record.json").string(), record);
  write_checksums(record_dir.string());
  // Seed 1 regenerates the demonstrations in format 2: refused against the old record.
  r = run("run " + m + " --out " + (dir_ / "before").string() + " -q --set 'sweep.grid.seed=[1]'");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("regenerated output has SHA-256"), std::string::npos) << r.output;
  // A file that is no record's is named; the format 1 file gives the record its digest.
  r = run("ledger migrate " + ledger.string() + " --demos " + format2);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("priorlab: " + format2 + ": SHA-256 "), std::string::npos) << r.output;
  r = run("ledger migrate " + ledger.string() + " --demos " + format1);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 demos record(s) given their episodes' digest"), std::string::npos) << r.output;
  EXPECT_EQ(read_json_file((record_dir / "record.json").string())["episodes_sha256"],
            demos_episodes_sha256(format2));
  r = run("run " + m + " --out " + (dir_ / "after").string() + " -q --set 'sweep.grid.seed=[1]'");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run("ledger add " + (dir_ / "after").string() + " " + ledger.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 run(s) recorded"), std::string::npos) << r.output;
}

// Portable kernels (docs/portability.md): config.json and every stage's provenance
// record them, the stage computes on one thread whatever --cores gives it, and oneDNN, ATen and
// OpenBLAS run their AVX2 (Haswell) kernels. A stage process that finds OpenBLAS loaded before it
// could set the core type (here: preloaded) executes itself again and learns the same bits.
TEST_F(RunnerTest, PortableKernelsAreRecordedAndCapEveryLibrary) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  const std::string body = R"({"name": "portable", "env": "pendulum", "kernels": "portable",
    "train": {"agent": {"name": "actor_critic", "warmup_steps": 60}, "steps": 120, "checkpoint_every": 100},
    "eval": {"episodes": 1}})";
  const std::string m = manifest("portable", body);
  Result r = run("run " + m + " --out " + (dir_ / "a").string() + " -q --jobs 1 --cores 2 --ledger none");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("portable kernels compute on one thread a stage"), std::string::npos) << r.output;
  const fs::path a = only_run_dir(dir_ / "a");
  EXPECT_EQ(read_json_file((a / "config.json").string()).value("kernels", ""), "portable");
  const json prov = read_json_file((a / "provenance.json").string());
  for (const char* kind : {"train", "eval"}) {
    SCOPED_TRACE(kind);
    const json st = prov["stages"][kind];
    EXPECT_EQ(st["threads"], 1);
    EXPECT_EQ(st["compute"]["kernels"], "portable");
    EXPECT_EQ(st["compute"]["byte_patches"], "scalar");
    EXPECT_EQ(st["kernels"]["onednn"], "avx2");
    EXPECT_EQ(st["kernels"]["aten"], "AVX2");
    EXPECT_EQ(st["kernels"]["openblas"], "Haswell");
  }
  EXPECT_TRUE(prov["machine"]["cpu_flags"].is_array());
  // OpenBLAS loaded before main: the stage executes itself again, with the same result.
  const char* openblas = "/usr/lib/x86_64-linux-gnu/libopenblas.so.0";
  if (fs::exists(openblas)) {
    ::setenv("LD_PRELOAD", openblas, 1);
    r = run("run " + m + " --out " + (dir_ / "b").string() + " -q --jobs 1 --ledger none");
    ::unsetenv("LD_PRELOAD");
    ASSERT_EQ(r.code, 0) << r.output;
    const fs::path b = only_run_dir(dir_ / "b");
    EXPECT_EQ(read_json_file((b / "provenance.json").string())["stages"]["train"]["kernels"]["openblas"],
              "Haswell");
    EXPECT_EQ(slurp(a / "metrics.csv"), slurp(b / "metrics.csv"));
    EXPECT_EQ(slurp(a / "eval.json"), slurp(b / "eval.json"));
  }
  // The bench takes the same setting and says what ran.
  r = run(
      R"(bench update --agent actor_critic --agent-config '{"warmup_steps": 40}' --env pendulum --updates 2 )"
      "--kernels portable --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const json bench = json::parse(last_line(r.output));
  EXPECT_EQ(bench["kernel_path"]["onednn"], "avx2");
  EXPECT_EQ(bench["kernel_path"]["openblas"], "Haswell");
  EXPECT_EQ(bench["environment"]["DNNL_MAX_CPU_ISA"], "AVX2");
}

// A run's encoder backend is its manifest's: the variable that chose it before is ignored by
// runs (with a warning), so no environment variable changes a result's bits unrecorded.
TEST_F(RunnerTest, TheEncoderVariablesNoLongerReachARunsStages) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  const std::string m = manifest("backend", R"({"name": "backend", "env": "pendulum",
    "train": {"agent": {"name": "actor_critic", "warmup_steps": 60}, "steps": 80}, "eval": {"episodes": 1}})");
  ::setenv("PRIORLAB_ENCODER_BACKEND", "torch", 1);
  Result r = run("run " + m + " --out " + (dir_ / "out").string() + " -q --ledger none");
  ::unsetenv("PRIORLAB_ENCODER_BACKEND");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(
      r.output.find("PRIORLAB_ENCODER_BACKEND=torch is ignored by runs: set the manifest's encoder_backend"),
      std::string::npos)
      << r.output;
  const json prov = read_json_file((only_run_dir(dir_ / "out") / "provenance.json").string());
  EXPECT_EQ(prov["stages"]["train"]["compute"]["encoder_backend"], "onednn");
}

// ---- Faults in the middle of a run (docs/testing.md, "Faults the suite provokes") ----

namespace {

std::string faulty_plugins() {
  return R"("plugin_paths": [")" + std::string(PRIORLAB_TEST_PLUGIN_DIR) + R"(/faulty", ")" +
         std::string(PRIORLAB_TEST_PLUGIN_DIR) + R"(/good"])";
}

// A prior saved before the seed became the host's (its config block has "seed") and the same prior saved
// since (no "seed" there) have one content hash, so the ledger's records of then hold for the same bits
// regenerated now; a different seed is a different hash.
TEST_F(RunnerTest, PriorContentHashIsTheSameWithTheSeedInTheConfigBlockOrInTheHostsRunSpec) {
  const fs::path stage = dir_ / "prior-stage";
  fs::create_directories(stage / "prior");
  std::ofstream(stage / "prior" / "member_0.pt", std::ios::binary) << "weights";
  write_json_file((stage / "stage-prior.json").string(),
                  {{"run", {{"prior", {{"name", "ensemble"}, {"seed", 7}}}}}});
  json doc = {{"config", {{"epochs", 100}, {"members", 5}}},
              {"demonstrations", (stage / "demos.h5").string()},
              {"fit", {{"seconds", 12.5}, {"train_nll", -2.4}}}};
  write_json_file((stage / "prior" / "prior.json").string(), doc);
  const std::string now = stage_content_hash(StageKind::prior, stage.string());
  // By hand: one line per file, sorted, of its name and SHA-256 (prior.json's in the old form).
  json old_form = {{"config", {{"epochs", 100}, {"members", 5}, {"seed", 7}}},
                   {"fit", {{"train_nll", -2.4}}}};
  EXPECT_EQ(now, sha256_hex("member_0.pt " + sha256_hex("weights") + "\nprior.json " +
                            sha256_hex(old_form.dump()) + "\n"));
  doc["config"]["seed"] = 7;
  write_json_file((stage / "prior" / "prior.json").string(), doc);
  EXPECT_EQ(stage_content_hash(StageKind::prior, stage.string()), now);
  doc["config"]["seed"] = 8;
  write_json_file((stage / "prior" / "prior.json").string(), doc);
  EXPECT_NE(stage_content_hash(StageKind::prior, stage.string()), now);
  // Without a run spec the seed is the default, 0, as the fit read it.
  doc["config"].erase("seed");
  write_json_file((stage / "prior" / "prior.json").string(), doc);
  fs::remove(stage / "stage-prior.json");
  old_form["config"]["seed"] = 0;
  EXPECT_EQ(stage_content_hash(StageKind::prior, stage.string()),
            sha256_hex("member_0.pt " + sha256_hex("weights") + "\nprior.json " +
                       sha256_hex(old_form.dump()) + "\n"));
}

// Each run folder's train error by the value of `key` in its config (e.g. env.fault).
std::map<std::string, json> train_stages_by(const fs::path& out, const std::string& pointer) {
  std::map<std::string, json> by;
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    if (!fs::exists(e.path() / "config.json")) continue;  // a run that never started
    json config = read_json_file((e.path() / "config.json").string());
    json p = read_json_file((e.path() / "provenance.json").string());
    json stage = p["stages"]["train"];
    stage["dir"] = e.path().string();
    by[config.value(json::json_pointer(pointer), std::string("?"))] = stage;
  }
  return by;
}

// The checkpoint a fault left: complete (its checksums hold) and at the step the error names.
void expect_checkpoint_kept(const json& stage, long step) {
  const fs::path checkpoint = fs::path(stage["dir"].get<std::string>()) / "checkpoint";
  EXPECT_TRUE(verify_checksums(checkpoint.string(), "checkpoint", true)) << checkpoint;
  EXPECT_EQ(read_json_file((checkpoint / "state.json").string())["step"].get<long>(), step) << checkpoint;
  EXPECT_NE(stage["error"].get<std::string>().find("checkpoint, at step " + std::to_string(step)),
            std::string::npos)
      << stage["error"];
}

}  // namespace

// A plugin that throws, writes past its observation, answers NaN or crashes in the middle of a
// run fails that run, naming the plugin, the step and the checkpoint it kept; the other runs of
// the sweep finish.
TEST_F(RunnerTest, AFaultyPluginFailsItsRunNamingItAndTheOthersFinish) {
  std::string m = manifest("faults", R"({"name": "faults", )" + faulty_plugins() + R"(,
    "env": {"name": "faulty_env"}, "train": {"agent": "random", "steps": 400, "checkpoint_every": 100},
    "eval": {"episodes": 1},
    "sweep": {"list": [{"env.fault": "none"}, {"env.fault": "throw", "env.at_step": 130},
      {"env.fault": "overflow", "env.at_step": 160}, {"env.fault": "segfault", "env.at_step": 190},
      {"env.fault": "nan_reward", "env.at_step": 120}, {"env.fault": "nan_obs", "env.at_step": 175},
      {"env.fault": "thread_throw", "env.at_step": 140}, {"env.fault": "noexcept_throw", "env.at_step": 145}]}})");
  fs::path out = dir_ / "out";
  Result r = run("run " + m + " --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  auto by = train_stages_by(out, "/env/fault");
  ASSERT_EQ(by.size(), 8u);
  EXPECT_EQ(by["none"]["status"], "complete");
  struct Expected {
    const char* fault;
    const char* says;
    long at;  // the run's step the fault struck at; 0: a crash, no message of the stage's own
  };
  for (const Expected& x : {
         Expected{"throw",
                  "environment 'faulty_env' failed in step at step 30: the simulator lost its connection",
                  130},
             Expected{"overflow",
                      "environment 'faulty_env' wrote past its observation of 12 bytes in step at step 10",
                      160},
             Expected{"nan_reward", "environment 'faulty_env' returned reward nan at step 20", 120},
             Expected{"nan_obs", "environment 'faulty_env' wrote observation[1] = inf in step at step 25",
                      175},
             // Thrown where nothing catches it: reported, not std::terminate's abort.
             Expected{
                 "thread_throw",
                 "a worker thread of the simulator failed (as asked) (thrown where nothing catches it: a "
                 "destructor, a noexcept function or a thread, in plugin library 'test_faulty'",
                 140},
             Expected{"noexcept_throw",
                      "a noexcept path of the simulator threw (as asked) (thrown where nothing catches it",
                      145},
#if defined(__SANITIZE_ADDRESS__)
             // AddressSanitizer's own SEGV report replaces the stage's handler (and aborts).
             Expected {
           "segfault", "killed by signal 6", 0
         }
       }) {
#else
                            Expected{"segfault", "killed by signal 11: crashed with signal 11 (Segmentation fault) in plugin library 'test_faulty'", 0}}) {
#endif
    const json& stage = by[x.fault];
    EXPECT_EQ(stage["status"], "failed") << x.fault;
    const std::string error = stage["error"].get<std::string>();
    EXPECT_NE(error.find(x.says), std::string::npos) << x.fault << ": " << error;
    EXPECT_NE(r.output.find(x.says), std::string::npos) << x.fault << " not shown:\n" << r.output;
    if (x.at > 0) {
      EXPECT_NE(error.find("train stopped at step " + std::to_string(x.at)), std::string::npos) << error;
      expect_checkpoint_kept(stage, 100);  // episodes of 50 steps: the checkpoint after step 100
    }
  }
  EXPECT_TRUE(fs::exists(fs::path(by["none"]["dir"].get<std::string>()) / "eval.json"));
}

TEST_F(RunnerTest, ANonFiniteLossStopsTheRunNamingTheTermAndKeepsTheLastCheckpoint) {
  std::string m = manifest("nan", R"({"name": "nan", )" + faulty_plugins() + R"(, "env": "pendulum",
    "train": {"agent": {"name": "test_agent", "fail_at_step": 250, "how": "nan_loss"}, "steps": 600,
              "checkpoint_every": 100}, "eval": {"episodes": 1}})");
  fs::path out = dir_ / "out";
  Result r = run("run " + m + " --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  const json stage = read_json_file((only_run_dir(out) / "provenance.json").string())["stages"]["train"];
  EXPECT_EQ(stage["status"], "failed") << stage;
  json with_dir = stage;
  with_dir["dir"] = only_run_dir(out).string();
  EXPECT_NE(stage["error"].get<std::string>().find(
                "train stopped at step 250 (episode 2): the agent's update gave loss = nan"),
            std::string::npos)
      << stage["error"];
  expect_checkpoint_kept(with_dir, 200);
  // Every finished episode is on disk: pendulum's 200-step episode 1.
  EXPECT_EQ(metrics_rows(only_run_dir(out) / "metrics.csv"), 1);
}

// The paper's own agent: an absurd learning rate turns the actor's output NaN (1e30: the weights
// stay finite, their products do not) or its Adam step non-finite (1e39, infinite in float); a
// prior that answers NaN stops the value penalty at the query, naming the prior.
TEST_F(RunnerTest, AnAbsurdLearningRateOrANanPriorStopsTheActorCriticNamingIt) {
  if (!have_torch_plugins()) GTEST_SKIP() << "needs the torch plugins";
  std::string m = manifest("nan_ac", R"({"name": "nan_ac", )" + faulty_plugins() + R"(, "env": "pendulum",
    "demos": {"demonstrator": "pendulum_swing_up", "count": 2, "keep": "all"},
    "prior": {"name": "nan_prior", "good_queries": 260},
    "train": {"agent": {"name": "actor_critic", "regulariser": "value_penalty", "warmup_steps": 250},
              "steps": 600, "checkpoint_every": 100},
    "eval": {"episodes": 1},
    "sweep": {"list": [{"method": "lr", "train.agent": {"name": "actor_critic", "regulariser": "entropy", "warmup_steps": 250, "lr": 1e30}},
                       {"method": "lr_inf", "train.agent": {"name": "actor_critic", "regulariser": "entropy", "warmup_steps": 250, "lr": 1e39}},
                       {"method": "nan_prior"}, {"method": "diverged", "prior.diverge": true}]}})");
  fs::path out = dir_ / "out";
  Result r = run("run " + m + " --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  // A prior fit that diverges is not saved, and the run that would read it does not start.
  EXPECT_NE(r.output.find("prior fit: train_nll = nan; the prior was not saved"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("skipped train method=diverged"), std::string::npos) << r.output;
  auto by = train_stages_by(out, "/method");
  ASSERT_EQ(by.size(), 3u) << r.output;
  // A learning rate that is infinite in float: the first update's Adam step makes the network
  // non-finite, and the step is refused at that update, naming the network.
  EXPECT_NE(by["lr_inf"]["error"].get<std::string>().find(
                "train stopped at step 250 (episode 2): Adam step of actor_critic's"),
            std::string::npos)
      << by["lr_inf"]["error"];
  expect_checkpoint_kept(by["lr_inf"], 200);
  EXPECT_NE(by["lr"]["error"].get<std::string>().find(
                "the policy's action[0] is nan at step 51 of an episode of 'pendulum'"),
            std::string::npos)
      << by["lr"]["error"];
  expect_checkpoint_kept(by["lr"], 200);
  EXPECT_NE(by["nan_prior"]["error"].get<std::string>().find(
                "prior 'nan_prior' answered mean nan, std 1.000000 for action[0]"),
            std::string::npos)
      << by["nan_prior"]["error"];
  expect_checkpoint_kept(by["nan_prior"], 200);
}

// One runner per output folder; a crashed (kill -9) runner leaves no lock behind; two runners
// whose output folders share their stages compute each stage once.
TEST_F(RunnerTest, OneRunnerPerFolderAndASharedStageIsComputedOnce) {
  std::string m = slow_manifest(3000, 1000, 400);
  fs::path out = dir_ / "out";
  pid_t first = spawn({"run", m, "--out", out.string()}, (dir_ / "first.log").string());
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / "runs") && !fs::is_empty(out / "runs"); }, 60));
  Result second = run("run " + m + " --out " + out.string());
  EXPECT_EQ(second.code, 2) << second.output;
  EXPECT_NE(second.output.find(out.string() + ": already in use by priorlab run slow.json, pid " +
                               std::to_string(first)),
            std::string::npos)
      << second.output;
  EXPECT_EQ(std::count(second.output.begin(), second.output.end(), '\n'), 1) << second.output;
  ::kill(first, SIGKILL);
  wait_exit(first);
  Result third = run("run " + m + " --out " + out.string());  // the orphaned stage may still be checkpointing
  EXPECT_EQ(third.code, 0) << third.output;

  // Two runners, two output folders, one set of stages (runs/ and stages/ are links to a shared
  // cache): the train stage runs in one of them; the other waits and reads its result.
  fs::path shared = dir_ / "shared", a = dir_ / "a", b = dir_ / "b";
  for (const auto& o : {a, b}) {
    fs::create_directories(o);
    fs::create_directories(shared / "runs");
    fs::create_directories(shared / "stages");
    fs::create_directory_symlink(shared / "runs", o / "runs");
    fs::create_directory_symlink(shared / "stages", o / "stages");
  }
  pid_t runner_a = spawn({"run", m, "--out", a.string()}, (dir_ / "a.log").string());
  // Until A's stage holds the stage (its provenance says running, which it writes once locked).
  ASSERT_TRUE(wait_for(
      [&] {
        if (fs::is_empty(shared / "runs")) return false;
        const fs::path prov = fs::directory_iterator(shared / "runs")->path() / "provenance.json";
        try {
          return fs::exists(prov) && read_json_file(prov.string())["stages"]["train"]["status"] == "running";
        } catch (const UserError&) {
          return false;  // caught between its write and its rename
        }
      },
      60));
  Result runner_b = run("run " + m + " --out " + b.string());
  EXPECT_EQ(wait_exit(runner_a), 0) << slurp(dir_ / "a.log");
  EXPECT_EQ(runner_b.code, 0) << runner_b.output;
  EXPECT_NE(runner_b.output.find("waiting for train run: another runner is computing it"), std::string::npos)
      << runner_b.output;
  EXPECT_NE(runner_b.output.find("finished train run (computed by another runner)"), std::string::npos)
      << runner_b.output;
  const std::string log = slurp(only_run_dir(shared) / "log.txt");
  for (const std::string start : {"[stage] train ", "[stage] eval "}) {
    std::size_t starts = 0;
    for (std::size_t at = log.find(start); at != std::string::npos; at = log.find(start, at + 1)) ++starts;
    EXPECT_EQ(starts, 1u) << start << "\n" << log;
  }
  EXPECT_EQ(metrics_rows(only_run_dir(shared) / "metrics.csv"), 15);
}

// A run folder's append-only records are checked on resume up to the checkpoint's last row, and a
// finished stage seals what it wrote: plan, ledger add and report refuse a changed metrics.csv
// naming it; put back, everything goes on.
TEST_F(RunnerTest, SealedRunFilesAreRefusedWhenChanged) {
  std::string m = slow_manifest(3000, 400, 400);
  fs::path out = dir_ / "out";
  const fs::path run_dir = interrupted_after_a_checkpoint(m, out);
  ASSERT_FALSE(run_dir.empty());
  const fs::path metrics = run_dir / "metrics.csv";
  auto change_a_digit = [](std::string text, std::size_t from) {
    const std::size_t at = text.find_first_of("0123456789", from);
    text[at] = text[at] == '9' ? '8' : '9';
    return text;
  };
  const std::string good = slurp(metrics);
  std::ofstream(metrics, std::ios::binary) << change_a_digit(good, good.find('\n') + 1);  // the first row
  Result r = run("run " + m + " --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find(metrics.string() + ": its first "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("differ from what the checkpoint recorded"), std::string::npos) << r.output;
  std::ofstream(metrics, std::ios::binary) << good;
  r = run("run " + m + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(verify_checksums(run_dir.string(), "train stage", true, "checksums-train.json"));
  EXPECT_TRUE(verify_checksums(run_dir.string(), "eval stage", true, "checksums-eval.json"));

  const std::string finished = slurp(metrics);
  std::ofstream(metrics, std::ios::binary)
      << change_a_digit(finished, finished.rfind('\n', finished.size() - 2));
  const fs::path ledger = dir_ / "ledger";
  for (const std::string& command :
       {"plan " + m + " --out " + out.string(), "ledger add " + out.string() + " " + ledger.string(),
        "report " + out.string()}) {
    Result x = run(command);
    EXPECT_NE(x.code, 0) << command << "\n" << x.output;
    EXPECT_NE(x.output.find(metrics.string() + ": content differs from its SHA-256 in checksums-train.json"),
              std::string::npos)
        << command << "\n"
        << x.output;
  }
  EXPECT_FALSE(fs::exists(ledger / "runs" / run_dir.filename())) << "nothing recorded from a changed run";
  std::ofstream(metrics, std::ios::binary) << finished;
  r = run("ledger add " + out.string() + " " + ledger.string());
  EXPECT_EQ(r.code, 0) << r.output;
}

// A checkpoint changed on disk is refused on resume, naming the file (a changed prior or
// demonstration file: DemosPriorTrainEvalWithTheValuePenaltyEndToEnd).
TEST_F(RunnerTest, ACorruptCheckpointIsRefusedOnResumeNamingTheFile) {
  std::string m = slow_manifest(3000, 400, 400);
  fs::path out = dir_ / "out";
  const fs::path run_dir = interrupted_after_a_checkpoint(m, out);
  ASSERT_FALSE(run_dir.empty());
  const fs::path state = run_dir / "checkpoint" / "agent" / "state.txt";
  const std::string good = slurp(state);
  std::string bad = good;
  bad[0] = bad[0] == '9' ? '8' : '9';  // another step count: a silently different run, if loaded
  std::ofstream(state, std::ios::binary) << bad;
  Result r = run("run " + m + " --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find(state.string() + ": content differs from its SHA-256 in checksums.json"),
            std::string::npos)
      << r.output;
  std::ofstream(state, std::ios::binary) << good;
  r = run("run " + m + " --out " + out.string());
  EXPECT_EQ(r.code, 0) << r.output;
}
