// Adaptive search (sweep.search) end to end with the real Optuna (python3-optuna): the bowl task
// of the test plugins pays -(a - 0.3)^2 a step, so its best setting is known.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <set>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include "cli_process.h"
#include "core/json_util.h"
#include "host_fixture.h"
#include "reporting/plots.h"
#include "search/search.h"

using namespace priorlab;
namespace fs = std::filesystem;

namespace {

using Result = testkit::CliResult;

Result run(const std::string& args) { return testkit::run_cli(args); }

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  return testkit::spawn_cli(args, log);
}

bool have_optuna() {
  return std::system((search_python() + " -c 'import optuna' >/dev/null 2>&1").c_str()) == 0;
}

// A search over the constant action of the bowl task: `search` is merged into sweep.search.
json bowl_manifest(const json& search, const json& train = json::object()) {
  json m = {{"name", "bowl"},
            {"plugin_paths", {std::string(PRIORLAB_TEST_PLUGIN_DIR) + "/good"}},
            {"env", {{"name", "test_bowl"}}},
            {"train", {{"agent", "test_constant"}, {"steps", 30}, {"checkpoint_every", 30}}},
            {"eval", {{"episodes", 1}}},
            {"sweep",
             {{"search",
               {{"parameters", {{"train.agent.value", {{"type", "float"}, {"low", -1}, {"high", 1}}}}},
                {"objective", {{"metric", "last_training_return"}, {"window", 3}}},
                {"trials", 6}}}}}};
  for (auto it = search.begin(); it != search.end(); ++it) m["sweep"]["search"][it.key()] = it.value();
  for (auto it = train.begin(); it != train.end(); ++it) m["train"][it.key()] = it.value();
  return m;
}

fs::path write_manifest(const fs::path& dir, const json& m) {
  const fs::path file = dir / "bowl.json";
  std::ofstream(file) << m.dump(2);
  return file;
}

json snapshot(const fs::path& out, const std::string& study = "bowl") {
  return read_json_file((out / "search" / (study + ".json")).string());
}

double value_of(const json& trial) { return trial["params"]["train.agent.value"].get<double>(); }

}  // namespace

TEST(Search, TrainingReturnWindowsAgainstHandValues) {
  EXPECT_DOUBLE_EQ(best_window_mean({1, 5, 3, 4, -2}, 2), 4.0);  // (5 + 3) / 2
  EXPECT_DOUBLE_EQ(last_window_mean({1, 5, 3, 4, -2}, 2), 1.0);  // (4 - 2) / 2
  EXPECT_DOUBLE_EQ(best_window_mean({1, 5}, 20), 3.0);           // fewer than the window: all
  EXPECT_DOUBLE_EQ(last_window_mean({2, 4, 9}, 1), 9.0);
  EXPECT_TRUE(std::isnan(best_window_mean({}, 3)));
}

TEST(Search, TrainingCurveForThePrunerAgainstHandValues) {
  // Two runs' (episode end step, return); the first has its episodes to step 35, the second to 20.
  const std::vector<std::vector<std::pair<double, double>>> runs = {{{5, 1}, {10, 3}, {20, 5}, {30, 7}},
                                                                    {{8, -1}, {20, 1}}};
  // interval 10, window 2: step 10: (1+3)/2 = 2 and -1 -> 0.5; step 20: (3+5)/2 = 4 and 0 -> 2.
  // Step 30 is past the second run's reachable 20: not yet known.
  const auto curve = training_curve(runs, {35, 20}, 10, 2);
  ASSERT_EQ(curve.size(), 2u);
  EXPECT_EQ(curve[0].first, 10);
  EXPECT_DOUBLE_EQ(curve[0].second, 0.5);
  EXPECT_EQ(curve[1].first, 20);
  EXPECT_DOUBLE_EQ(curve[1].second, 2.0);
  // A step at which a run has no finished episode yet is left out (step 5: the second run has none).
  const auto early = training_curve(runs, {35, 20}, 5, 1);
  ASSERT_FALSE(early.empty());
  EXPECT_EQ(early[0].first, 10);  // (3 + (-1)) / 2
  EXPECT_DOUBLE_EQ(early[0].second, 1.0);
  EXPECT_TRUE(training_curve(runs, {35, 0}, 10, 2).empty());
}

TEST(Search, ABadSearchBlockIsOneLineNamingItsPointer) {
  const fs::path dir = testkit::scratch_dir("bad");
  struct Case {
    json search;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{{"parameters", {{"train.agent.value", {{"type", "float"}, {"low", 1}, {"high", -1}}}}}},
       "/sweep/search/parameters/train.agent.value: low must be below high"},
      {{{"parameters", {{"train.agent.value", {{"type", "float"}, {"low", 0}, {"high", 1}, {"log", true}}}}}},
       "/sweep/search/parameters/train.agent.value: a log range needs low > 0"},
      {{{"sampler", {{"name", "grid"}}}}, "/sweep/search/sampler/name"},
      {{{"trials", 0}}, "/sweep/search/trials"},
      {{{"pruner", json::object()}}, "/sweep/search/pruner"},
      {{{"direction", "minimize"}, {"pruner", {{"interval_steps", 10}}}},
       "/sweep/search/pruner: the pruner judges the training return"},
      {{{"parameters", {{"train.agent.no_such_setting", {{"choices", {1, 2}}}}}}},
       "/sweep/search/parameters: the settings at their lower bounds do not make a valid manifest"},
  };
  for (const auto& c : cases) {
    json m = bowl_manifest({});
    for (auto it = c.search.begin(); it != c.search.end(); ++it) m["sweep"]["search"][it.key()] = it.value();
    const fs::path file = write_manifest(dir, m);
    Result r = run("run " + file.string() + " --out " + (dir / "out").string());
    EXPECT_NE(r.code, 0) << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << c.says << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir / "out" / "search" / "bowl.journal"))
        << "no trial may be asked for: " << c.says;
  }
}

TEST(Search, SeededTpeFindsTheBowlsBottomBeatsRandomTrialsAndResumesItsStudy) {
  if (!have_optuna()) GTEST_SKIP() << "python3-optuna is not installed (tools/bootstrap)";
  const fs::path dir = testkit::scratch_dir("tpe");
  const int trials = 14, startup = 5;
  std::map<std::string, json> studies;
  for (const std::string sampler : {"tpe", "random"}) {
    const fs::path sub = dir / sampler;
    fs::create_directories(sub);
    const fs::path file = write_manifest(
        sub, bowl_manifest({{"trials", trials},
                            {"sampler", {{"name", sampler}, {"seed", 3}, {"startup_trials", startup}}}}));
    Result r = run("run " + file.string() + " --out " + (sub / "out").string() + " --jobs 1 --quiet");
    ASSERT_EQ(r.code, 0) << r.output;
    studies[sampler] = snapshot(sub / "out");
    ASSERT_EQ(studies[sampler]["trials"].size(), static_cast<std::size_t>(trials));
  }
  // Past its random start, TPE proposes near the bottom (0.3), where random trials do not stay.
  auto later_mean = [&](const json& s) {
    double sum = 0;
    int n = 0;
    for (const auto& t : s["trials"])
      if (t["number"].get<int>() >= startup) sum += t["value"].get<double>(), ++n;
    return sum / n;
  };
  const json& tpe = studies["tpe"];
  EXPECT_NEAR(value_of(tpe["best"]), 0.3, 0.1) << tpe["best"].dump();
  EXPECT_GT(later_mean(tpe), later_mean(studies["random"]));
  EXPECT_GE(tpe["best"]["value"].get<double>(), studies["random"]["best"]["value"].get<double>());
  // Every trial is an ordinary run: its folder, its train and eval stages, and the plan lists it.
  for (const auto& t : tpe["trials"]) {
    ASSERT_EQ(t["state"], "complete");
    ASSERT_EQ(t["runs"].size(), 1u);
    EXPECT_TRUE(fs::exists(dir / "tpe" / "out" / t["runs"][0].get<std::string>() / "eval.json"));
  }
  const json plan = read_json_file((dir / "tpe" / "out" / "plans" / "bowl.json").string());
  EXPECT_EQ(plan["runs"].size(), static_cast<std::size_t>(trials));
  // Rerunning finds the study full: nothing is asked or run again, and the study is unchanged.
  Result again = run("run " + (dir / "tpe" / "bowl.json").string() + " --out " +
                     (dir / "tpe" / "out").string() + " --jobs 1 --quiet");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(again.output.find("search: trial"), std::string::npos) << again.output;
  EXPECT_EQ(snapshot(dir / "tpe" / "out")["best"]["number"], tpe["best"]["number"]);
  // report shows the study: its best trial, the parameter's importance and the figure.
  Result report = run("report " + (dir / "tpe" / "out").string() + " --plots " + (dir / "plots").string());
  ASSERT_EQ(report.code, 0) << report.output;
  EXPECT_NE(report.output.find("## Search: study bowl"), std::string::npos) << report.output;
  EXPECT_NE(report.output.find("| train.agent.value | 1 |"), std::string::npos) << report.output;
  EXPECT_TRUE(fs::exists(dir / "plots" / "search_bowl.png"));
}

TEST(Search, TwoWorkersOnOneJournalRunEveryTrialOnceAndNoMore) {
  if (!have_optuna()) GTEST_SKIP() << "python3-optuna is not installed (tools/bootstrap)";
  const fs::path dir = testkit::scratch_dir("workers");
  const int trials = 7;
  // Each worker has its own output folder (one runner per folder); the study is in one journal.
  const fs::path file = write_manifest(dir, bowl_manifest({{"trials", trials},
                                                           {"sampler", {{"name", "random"}, {"seed", 1}}},
                                                           {"storage", (dir / "study.journal").string()}}));
  pid_t a =
      spawn({"run", file.string(), "--out", (dir / "a").string(), "--jobs", "1"}, (dir / "a.log").string());
  pid_t b =
      spawn({"run", file.string(), "--out", (dir / "b").string(), "--jobs", "1"}, (dir / "b.log").string());
  int sa = 0, sb = 0;
  ::waitpid(a, &sa, 0);
  ::waitpid(b, &sb, 0);
  ASSERT_TRUE(WIFEXITED(sa) && WEXITSTATUS(sa) == 0);
  ASSERT_TRUE(WIFEXITED(sb) && WEXITSTATUS(sb) == 0);
  // The study as the journal holds it once both are done.
  const json s = optuna_bridge(
      "summary",
      {{"search",
        {{"storage", (dir / "study.journal").string()}, {"study", "bowl"}, {"direction", "maximize"}}}});
  ASSERT_EQ(s["trials"].size(), static_cast<std::size_t>(trials)) << s.dump();
  std::set<int> numbers;
  std::set<std::string> folders;
  for (const auto& t : s["trials"]) {
    EXPECT_EQ(t["state"], "complete") << t.dump();
    numbers.insert(t["number"].get<int>());
    ASSERT_EQ(t["runs"].size(), 1u);
    folders.insert(t["runs"][0].get<std::string>());
  }
  EXPECT_EQ(numbers.size(), static_cast<std::size_t>(trials));
  EXPECT_EQ(folders.size(), static_cast<std::size_t>(trials)) << "two trials ran the same settings";
  // Both workers took part (each log names the trials it ran).
  auto ran = [&](const std::string& log) {
    std::ifstream in(dir / log);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    return text.find(": last_training_return = ") != std::string::npos;
  };
  EXPECT_TRUE(ran("a.log") && ran("b.log"));
}

TEST(Search, AKilledStudyLosesNoFinishedTrialAndItsRunningTrialResumes) {
  if (!have_optuna()) GTEST_SKIP() << "python3-optuna is not installed (tools/bootstrap)";
  const fs::path dir = testkit::scratch_dir("kill");
  const int trials = 4;
  // A slow agent (a sleep per step), so that the kill finds a trial's run halfway.
  json m = bowl_manifest(
      {{"trials", trials},
       {"sampler", {{"name", "random"}, {"seed", 2}}},
       {"parameters", {{"env.target", {{"type", "float"}, {"low", 0}, {"high", 1}}}}}},
      {{"agent", {{"name", "test_agent"}, {"sleep_us", 20000}}}, {"steps", 200}, {"checkpoint_every", 20}});
  const fs::path file = write_manifest(dir, m);
  const std::vector<std::string> args = {"run", file.string(), "--out", (dir / "out").string(), "--jobs",
                                         "1"};
  pid_t pid = spawn(args, (dir / "first.log").string());
  // Wait for the second trial's run to be under way, then kill the worker outright.
  const fs::path log = dir / "first.log";
  for (int i = 0; i < 600; ++i) {
    std::ifstream in(log);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    if (text.find("search: trial 1:") != std::string::npos &&
        text.find("started train") != text.rfind("started train"))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the stage checkpoints and exits
  Result second = run("run " + file.string() + " --out " + (dir / "out").string() + " --jobs 1");
  ASSERT_EQ(second.code, 0) << second.output;
  EXPECT_NE(second.output.find("search: trial 1 (resumed from a killed worker)"), std::string::npos)
      << second.output;
  EXPECT_EQ(second.output.find("search: trial 0:"), std::string::npos)
      << "trial 0 had finished: " << second.output;
  const json s = snapshot(dir / "out");
  ASSERT_EQ(s["trials"].size(), static_cast<std::size_t>(trials)) << s.dump();
  for (const auto& t : s["trials"]) EXPECT_EQ(t["state"], "complete") << t.dump();
  // The resumed trial's run went on from its checkpoint, not from step 0.
  std::ifstream in(dir / "out" / s["trials"][1]["runs"][0].get<std::string>() / "log.txt");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("resuming at step"), std::string::npos) << text;
}

TEST(Search, AFailedTrialIsToldFailedNeverAZero) {
  if (!have_optuna()) GTEST_SKIP() << "python3-optuna is not installed (tools/bootstrap)";
  const fs::path dir = testkit::scratch_dir("fail");
  // fail_at_step 5 makes the run throw; 0 never fails.
  json m = bowl_manifest({{"trials", 4},
                          {"sampler", {{"name", "random"}, {"seed", 0}}},
                          {"parameters", {{"train.agent.fail_at_step", {{"choices", {0, 5}}}}}}},
                         {{"agent", {{"name", "test_agent"}}}});
  const fs::path file = write_manifest(dir, m);
  Result r = run("run " + file.string() + " --out " + (dir / "out").string() + " --jobs 1");
  const json s = snapshot(dir / "out");
  int failed = 0, complete = 0;
  for (const auto& t : s["trials"]) {
    if (t["params"]["train.agent.fail_at_step"] == 5) {
      EXPECT_EQ(t["state"], "fail") << t.dump();
      EXPECT_TRUE(t["value"].is_null()) << t.dump();
      EXPECT_NE(t["why"].get<std::string>().find("failing agent failed at step 5"), std::string::npos)
          << t.dump();
      ++failed;
    } else {
      EXPECT_EQ(t["state"], "complete") << t.dump();
      ++complete;
    }
  }
  ASSERT_GT(failed, 0) << s.dump();
  ASSERT_GT(complete, 0) << s.dump();
  EXPECT_EQ(r.code, 1) << "a failed trial fails the command, as a failed run of a sweep does\n" << r.output;
}

namespace {

// The median of `values` as numpy's percentile computes it (linear between the middle two).
double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

}  // namespace

TEST(Search, TheMedianPrunerStopsTrialsBelowItsReferencesAndTheVerdictsDoNotDependOnTiming) {
  if (!have_optuna()) GTEST_SKIP() << "python3-optuna is not installed (tools/bootstrap)";
  const fs::path dir = testkit::scratch_dir("prune");
  const int trials = 6, startup = 2, steps = 800, interval = 100, warmup = 300;
  const json search = {
      {"trials", trials},
      {"sampler", {{"name", "random"}, {"seed", 4}}},
      {"pruner", {{"interval_steps", interval}, {"startup_trials", startup}, {"warmup_steps", warmup}}}};
  // The same study twice: with a slow agent, which the watcher sees training and stops; and with
  // a fast one, whose runs finish before the watcher looks, pruned by its whole curve when told.
  std::map<std::string, json> studies;
  for (const std::string pace : {"slow", "fast"}) {
    const fs::path sub = dir / pace;
    fs::create_directories(sub);
    json m = bowl_manifest(search, {{"steps", steps}, {"checkpoint_every", 100}});
    m["train"]["agent"] = {{"name", "test_constant"}, {"sleep_us", pace == "slow" ? 10000 : 0}};
    const fs::path file = write_manifest(sub, m);
    Result r = run("run " + file.string() + " --out " + (sub / "out").string() + " --jobs 1");
    ASSERT_EQ(r.code, 0) << "a pruned trial is not a failure\n" << r.output;
    studies[pace] = snapshot(sub / "out");
    ASSERT_EQ(studies[pace]["trials"].size(), static_cast<std::size_t>(trials));
    if (pace == "slow") {
      EXPECT_NE(r.output.find(" pruned at step "), std::string::npos) << r.output;
      Result status = run("status " + (sub / "out").string());
      EXPECT_NE(status.output.find("train pruned: trial "), std::string::npos) << status.output;
    }
  }
  const json& slow = studies["slow"];
  int pruned = 0, complete = 0, stopped_early = 0;
  std::map<int, const json*> by_number;
  for (const auto& t : slow["trials"]) by_number[t["number"].get<int>()] = &t;
  for (const auto& t : slow["trials"]) {
    const int number = t["number"].get<int>();
    const fs::path run_dir = dir / "slow" / "out" / t["runs"][0].get<std::string>();
    // The rule by hand: the references are the trials complete before it (one worker); at each
    // step its best value so far against their median there.
    std::vector<const json*> refs;
    for (int k = 0; k < number; ++k)
      if ((*by_number[k])["state"] == "complete") refs.push_back(by_number[k]);
    long first_below = -1;
    double best = -INFINITY;
    for (const auto& point : t["curve"]) {
      const long step = point[0].get<long>();
      best = std::max(best, point[1].get<double>());
      std::vector<double> there;
      for (const json* r : refs)
        for (const auto& q : (*r)["curve"])
          if (q[0].get<long>() == step) there.push_back(q[1].get<double>());
      if (step >= warmup && static_cast<int>(refs.size()) >= startup && !there.empty() &&
          best < median(there)) {
        first_below = step;
        break;
      }
    }
    if (t["state"] == "pruned") {
      ++pruned;
      EXPECT_EQ(t["pruned_at"].get<long>(), first_below) << t.dump();
      EXPECT_EQ(t["curve"].back()[0].get<long>(), first_below) << "the curve as the pruner judged it";
      EXPECT_FALSE(fs::exists(run_dir / "eval.json")) << "a pruned trial is not evaluated";
      stopped_early += metrics_points(run_dir.string(), false).back().first < steps;
    } else {
      ASSERT_EQ(t["state"], "complete") << t.dump();
      ++complete;
      EXPECT_EQ(first_below, -1) << t.dump();
      // Every step before the last (at the last, the objective scores it).
      EXPECT_EQ(t["curve"].size(), static_cast<std::size_t>((steps - 1) / interval)) << t.dump();
    }
  }
  EXPECT_GT(pruned, 0) << slow.dump();
  EXPECT_GT(complete, startup) << slow.dump();
  EXPECT_GT(stopped_early, 0) << "the watcher stopped a pruned run before its end";
  // Exact: the fast study's trials end the same way, at the same steps, with the same curves.
  const json& fast = studies["fast"];
  for (std::size_t i = 0; i < static_cast<std::size_t>(trials); ++i) {
    EXPECT_EQ(fast["trials"][i]["params"], slow["trials"][i]["params"]);
    EXPECT_EQ(fast["trials"][i]["state"], slow["trials"][i]["state"]) << i;
    EXPECT_EQ(fast["trials"][i]["pruned_at"], slow["trials"][i]["pruned_at"]) << i;
    EXPECT_EQ(fast["trials"][i]["curve"], slow["trials"][i]["curve"]) << i;
  }
  // report lists the pruned trials with their step.
  Result report = run("report " + (dir / "slow" / "out").string());
  EXPECT_NE(report.output.find(" pruned at step "), std::string::npos) << report.output;
}
