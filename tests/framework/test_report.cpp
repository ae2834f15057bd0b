// Report numbers against hand computation.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "host_fixture.h"
#include "records/records.h"
#include "reporting/plots.h"
#include "reporting/report.h"
#include "reporting/report_site.h"

using namespace priorlab;

TEST(Report, InterquartileMeanMatchesScipyTrimMean) {
  // scipy.stats.trim_mean([1..8], 0.25): cut 2 at each end -> mean(3,4,5,6) = 4.5
  EXPECT_DOUBLE_EQ(interquartile_mean({8, 1, 7, 2, 6, 3, 5, 4}), 4.5);
  // n = 5: int(1.25) = 1 cut each end -> mean(2, 3, 10) = 5
  EXPECT_DOUBLE_EQ(interquartile_mean({1, 2, 3, 10, 100}), 5.0);
  EXPECT_DOUBLE_EQ(interquartile_mean({4}), 4.0);
}

TEST(Report, SampleSd) {
  EXPECT_NEAR(sample_sd({2, 4, 4, 4, 5, 5, 7, 9}), 2.138089935, 1e-9);
  EXPECT_EQ(sample_sd({3}), 0.0);
}

TEST(Report, BootstrapIntervalBracketsTheMeanAndCollapsesWithoutSpread) {
  auto ci = stratified_bootstrap_ci({{90, 90, 90}});
  EXPECT_DOUBLE_EQ(ci.first, 90);
  EXPECT_DOUBLE_EQ(ci.second, 90);
  ci = stratified_bootstrap_ci({{0, 100}});
  EXPECT_GE(ci.first, 0);
  EXPECT_LE(ci.first, 10);  // all-zero resamples happen a quarter of the time
  EXPECT_GE(ci.second, 90);
  // Two strata: the statistic is the mean of the strata means; stratum {50} has no spread.
  ci = stratified_bootstrap_ci({{50}, {0, 100}});
  EXPECT_GE(ci.first, 25 - 1e-9);
  EXPECT_LE(ci.second, 75 + 1e-9);
  // Deterministic for a seed.
  EXPECT_EQ(stratified_bootstrap_ci({{1, 5, 9}}, 500, 0.95, 7),
            stratified_bootstrap_ci({{1, 5, 9}}, 500, 0.95, 7));
}

TEST(Report, WilsonIntervalByHand) {
  // 48/50: p = 0.96, z^2 = 3.841459: centre (0.96 + 0.038415) / 1.076829 = 0.927180,
  // half 1.96 sqrt(0.96 * 0.04 / 50 + 3.841459 / 10000) / 1.076829 = 0.061781.
  auto ci = wilson_interval(48, 50);
  EXPECT_NEAR(ci.first, 0.865399, 1e-5);
  EXPECT_NEAR(ci.second, 0.988961, 1e-5);
  // No successes: the lower end is 0 and the upper z^2 / (n + z^2).
  ci = wilson_interval(0, 50);
  EXPECT_NEAR(ci.first, 0.0, 1e-12);
  EXPECT_NEAR(ci.second, 3.841459 / (50 + 3.841459), 1e-6);
  EXPECT_TRUE(std::isnan(wilson_interval(0, 0).first));
}

TEST(Report, ProbabilityOfImprovementByHand) {
  // Task 1: x = {90, 80}, y = {80, 70}: pairs 90>80, 90>70, 80=80 (half), 80>70 -> 3.5 / 4.
  // Task 2: x = {50}, y = {60, 40}: 0 + 1 -> 1 / 2. Mean over tasks: (0.875 + 0.5) / 2.
  std::vector<std::vector<double>> x{{90, 80}, {50}}, y{{80, 70}, {60, 40}};
  EXPECT_DOUBLE_EQ(probability_of_improvement(x, y), 0.6875);
  EXPECT_DOUBLE_EQ(probability_of_improvement(y, x), 1 - 0.6875);
  // A task only one method has does not count.
  EXPECT_DOUBLE_EQ(probability_of_improvement({{1}, {5}}, {{0}, {}}), 1.0);
  auto ci = probability_of_improvement_ci(x, y, 2000, 3);
  EXPECT_LE(ci.first, 0.6875);
  EXPECT_GE(ci.second, 0.6875);
  EXPECT_GE(ci.first, 0.25);  // task 1 resamples give 0.5..1, task 2 0..1: the mean is at least 0.25
  // No spread: the interval collapses.
  ci = probability_of_improvement_ci({{2, 2}}, {{1, 1}}, 200, 0);
  EXPECT_DOUBLE_EQ(ci.first, 1.0);
  EXPECT_DOUBLE_EQ(ci.second, 1.0);
  auto iqm = interquartile_mean_ci({{4, 4, 4}, {4}}, 100, 0);
  EXPECT_DOUBLE_EQ(iqm.first, 4.0);
  EXPECT_DOUBLE_EQ(iqm.second, 4.0);
}

TEST(Report, BootstrapBandByHand) {
  // Two runs that differ at the second point only: resampled means there are 0, 0.5 or 1 with
  // probabilities 1/4, 1/2, 1/4, so the 95% band is [0, 1]; at the first point both are 0.2.
  CurveBand band = bootstrap_band({{0.2, 0.0, std::nan("")}, {0.2, 1.0, 0.4}}, 4000, 1);
  EXPECT_DOUBLE_EQ(band.mean[0], 0.2);
  EXPECT_DOUBLE_EQ(band.low[0], 0.2);
  EXPECT_DOUBLE_EQ(band.high[0], 0.2);
  EXPECT_DOUBLE_EQ(band.mean[1], 0.5);
  EXPECT_DOUBLE_EQ(band.low[1], 0.0);
  EXPECT_DOUBLE_EQ(band.high[1], 1.0);
  // Where one run has no value yet, the mean is over the runs that have one.
  EXPECT_DOUBLE_EQ(band.mean[2], 0.4);
  EXPECT_DOUBLE_EQ(band.low[2], 0.4);
  // Three runs {0, 0, 1}: means 0, 1/3, 2/3, 1 with probabilities 8, 12, 6, 1 in 27: the 2.5%
  // point is 0 and the 97.5% point 1 (P(mean <= 2/3) = 26/27 < 0.975).
  band = bootstrap_band({{0.0}, {0.0}, {1.0}}, 20000, 2);
  EXPECT_NEAR(band.mean[0], 1.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(band.low[0], 0.0);
  EXPECT_DOUBLE_EQ(band.high[0], 1.0);
}

TEST(Report, SampleEfficiencyByHand) {
  std::vector<double> grid{0, 25, 50, 75, 100};
  // SAC's mean curve ends at 0.6; ours' mean is (0.1, 0.5, 0.7, 0.8, 0.9): first >= 0.6 at step 50.
  std::vector<std::vector<double>> sac{{0, 0.1, 0.3, 0.5, 0.4}, {0, 0.2, 0.5, 0.7, 0.8}};
  std::vector<std::vector<double>> ours{{0.1, 0.4, 0.6, 0.8, 0.9}, {0.1, 0.6, 0.8, 0.8, 0.9}};
  SampleEfficiency e = sample_efficiency(grid, sac, ours, 4000, 5);
  EXPECT_DOUBLE_EQ(e.target, 0.6);
  EXPECT_TRUE(e.reached);
  EXPECT_DOUBLE_EQ(e.step, 50);
  EXPECT_DOUBLE_EQ(e.fraction, 0.5);
  // Resamples: SAC's final is 0.4, 0.6 or 0.8; ours' mean curve reaches 0.4 at 25 in 3 of 4
  // resamples (50 in the other), 0.6 at 25 (1/4) or 50, 0.8 at 50 (1/4) or 75: the interval
  // spans [0.25, 0.75] and ours always gets there.
  EXPECT_DOUBLE_EQ(e.low, 0.25);
  EXPECT_DOUBLE_EQ(e.high, 0.75);
  EXPECT_DOUBLE_EQ(e.reached_share, 1.0);
  // Reading 2: SAC's own mean curve (0, 0.15, 0.4, 0.6, 0.6) first reaches its final 0.6 at 75,
  // so ours' 50 is 2/3 of SAC's own step. Resampled: SAC {0}x2 gives target 0.4 first reached
  // at 75 (ours: 25 or 50), {1}x2 gives 0.8 at 100 (ours: 50 or 75), mixed gives 0.6 at 75.
  EXPECT_DOUBLE_EQ(e.sac_step, 75);
  EXPECT_DOUBLE_EQ(e.of_sac_step, 50.0 / 75.0);
  EXPECT_DOUBLE_EQ(e.of_sac_low, 25.0 / 75.0);
  EXPECT_DOUBLE_EQ(e.of_sac_high, 75.0 / 100.0);
  // Ours never reaching SAC's final value: no step, and a statement rather than a number.
  e = sample_efficiency(grid, sac, {{0, 0.1, 0.2, 0.2, 0.3}}, 500, 5);
  EXPECT_FALSE(e.reached);
  EXPECT_TRUE(std::isnan(e.fraction));
  EXPECT_TRUE(std::isinf(e.high));
}

TEST(Report, CurvesOnAGridAreStepFunctionsAndTheEmaFollows) {
  std::vector<double> grid{0, 10, 20, 30};
  auto v = curve_on_grid({{5, 0.5}, {20, 1.0}}, grid);
  EXPECT_TRUE(std::isnan(v[0]));  // no episode has ended at step 0
  EXPECT_EQ(std::vector<double>(v.begin() + 1, v.end()), (std::vector<double>{0.5, 1.0, 1.0}));
  auto s = ema_smooth(grid, v, 10.0);
  EXPECT_TRUE(std::isnan(s[0]));
  EXPECT_DOUBLE_EQ(s[1], 0.5);  // starts at the first value
  double w = 1 - std::exp(-1.0);
  EXPECT_NEAR(s[2], 0.5 + w * 0.5, 1e-12);
  EXPECT_NEAR(s[3], s[2] + w * (1.0 - s[2]), 1e-12);
}

namespace {
// The paper's results-site layout, which the reports' tables follow.
const SiteLayout& paper_layout() {
  static const SiteLayout layout = parse_site_layout(
      read_json_file(std::string(PRIORLAB_SOURCE_DIR) + "/experiments/paper/site.layout.json"),
      "site.layout.json");
  return layout;
}

void write_run(const std::filesystem::path& dir, const std::string& method, const std::string& task, int seed,
               const std::vector<std::pair<bool, double>>& episodes) {
  std::filesystem::create_directories(dir);
  write_json_file((dir / "config.json").string(), {{"method", method}, {"task", task}, {"seed", seed}});
  // One train key per run folder: each is a policy of its own (BC's runs, which share one, are
  // written with write_draw_of below).
  update_stage_status(dir.string(), "train",
                      {{"status", "complete"}, {"key", "k-" + dir.filename().string()}});
  json eps = json::array();
  int successes = 0;
  for (const auto& [ok, d] : episodes) {
    eps.push_back({{"success", ok},
                   {"duration_s", d},
                   {"outcome", ok ? "success" : "collision"},
                   {"return", ok ? 1 : -1}});
    successes += ok;
  }
  write_json_file((dir / "eval.json").string(),
                  {{"aggregate", {{"success_rate", static_cast<double>(successes) / episodes.size()}}},
                   {"episodes", eps}});
  std::ofstream(dir / "metrics.csv") << MetricsWriter::header() << "100,1,1,1,100,1,success\n";
}
}  // namespace

TEST(Report, CellsAgainstHandComputedValuesWithThePaperBeside) {
  auto dir = testkit::scratch_dir("r");
  // value_penalty on left_turn_aggressive, 2 seeds: 3/4 and 1/4 successes -> 75%, 25%.
  write_run(dir / "a", "value_penalty", "left_turn_aggressive", 0,
            {{true, 10}, {true, 12}, {true, 14}, {false, 40}});
  write_run(dir / "b", "value_penalty", "left_turn_aggressive", 1,
            {{true, 20}, {false, 3}, {false, 3}, {false, 3}});
  write_run(dir / "c", "sac", "roundabout", 0, {{true, 40}, {true, 50}});
  auto runs = find_runs({dir.string()});
  ASSERT_EQ(runs.size(), 3u);
  json paper = json::parse(R"({"table2_success_rate_percent": {"value_penalty": {"left_turn_aggressive": 96}},
                              "table3_duration_seconds_mean_sd": {"value_penalty": {"left_turn_aggressive": [14.26, 1.24]}}})");
  json report = build_report(runs, paper, paper_layout());
  ASSERT_EQ(report["cells"].size(), 2u);
  const json& vp = report["cells"][0];  // sorted by task: left_turn_aggressive first
  EXPECT_EQ(vp["method"], "value_penalty");
  EXPECT_EQ(vp["runs"], 2);
  EXPECT_DOUBLE_EQ(vp["success_rate_mean"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(vp["success_rate_iqm"].get<double>(), 50.0);
  // Durations of the 4 successful episodes: 10, 12, 14, 20 -> mean 14, sd sqrt(56/3).
  EXPECT_DOUBLE_EQ(vp["duration_mean_s"].get<double>(), 14.0);
  EXPECT_NEAR(vp["duration_sd_s"].get<double>(), std::sqrt(56.0 / 3.0), 1e-12);
  EXPECT_EQ(vp["paper_success_rate"], 96);
  EXPECT_EQ(vp["paper_duration_s"], json({14.26, 1.24}));
  EXPECT_GE(vp["success_rate_ci95"][0].get<double>(), 25.0);
  EXPECT_LE(vp["success_rate_ci95"][1].get<double>(), 75.0);
  const json& sac = report["cells"][1];
  EXPECT_DOUBLE_EQ(sac["success_rate_mean"].get<double>(), 100.0);
  EXPECT_TRUE(sac["paper_success_rate"].is_null());

  std::string md = render_report(report, "markdown");
  EXPECT_NE(md.find("| left_turn_aggressive | value_penalty | 2 | 50.0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("14.00 ± 4.32"), std::string::npos) << md;
  EXPECT_NE(md.find("| 0.00 | 96 | 14.26 ± 1.24 |"), std::string::npos) << md;
  std::string csv = render_report(report, "csv");
  EXPECT_NE(csv.find("left_turn_aggressive,value_penalty,2,50,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",14,4.3204"), std::string::npos) << csv;
  std::string tex = render_report(report, "latex");
  EXPECT_NE(tex.find("left\\_turn\\_aggressive & value\\_penalty & 2 & 50.0"), std::string::npos) << tex;
  EXPECT_NE(tex.find("\\end{tabular}"), std::string::npos);
  EXPECT_EQ(json::parse(render_report(report, "json")), report);
}

// rliable's input: per method a runs x tasks matrix, rows by seed, columns by task name, null
// where a seed has no run on a task.
TEST(Report, ScoreMatricesAreRunsByTasksPerMethod) {
  auto dir = testkit::scratch_dir("scores");
  write_run(dir / "a", "value_penalty", "left_turn_aggressive", 0,
            {{true, 10}, {true, 12}, {true, 14}, {false, 40}});
  write_run(dir / "b", "value_penalty", "left_turn_aggressive", 1,
            {{true, 20}, {false, 3}, {false, 3}, {false, 3}});
  write_run(dir / "c", "value_penalty", "roundabout", 1, {{true, 40}, {false, 5}});
  write_run(dir / "d", "sac", "roundabout", 0, {{true, 40}, {true, 50}});
  json scores = score_matrices(find_runs({dir.string()}), "success_rate");
  EXPECT_EQ(scores["score"], "success_rate");
  EXPECT_EQ(scores["tasks"], json({"left_turn_aggressive", "roundabout"}));
  EXPECT_EQ(scores["methods"]["value_penalty"]["seeds"], json({0, 1}));
  EXPECT_EQ(scores["methods"]["value_penalty"]["matrix"], json::parse("[[0.75, null], [0.25, 0.5]]"));
  EXPECT_EQ(scores["methods"]["sac"]["matrix"], json::parse("[[null, 1.0]]"));
  EXPECT_EQ(score_matrices_csv(scores),
            "method,seed,left_turn_aggressive,roundabout\n"
            "sac,0,,1\n"
            "value_penalty,0,0.75,\n"
            "value_penalty,1,0.25,0.5\n");
  EXPECT_THROW(score_matrices(find_runs({dir.string()}), "no_such_field"), UserError);
}

TEST(Report, ARunTwoManifestsShareIsReportedUnderEachOnesLabels) {
  // One output folder, two manifests (the two left turns): SAC's run folder is in both plans,
  // written once with the aggressive task in its config.json; BC is one run for three seeds.
  auto dir = testkit::scratch_dir("r");
  write_run(dir / "runs" / "sac", "sac", "left_turn_aggressive", 0, {{true, 10}, {false, 3}});
  write_run(dir / "runs" / "bc_a", "bc", "left_turn_aggressive", 0, {{true, 10}});
  write_run(dir / "runs" / "bc_c", "bc", "left_turn_conservative", 0, {{false, 10}});
  write_run(dir / "runs" / "stale", "sac", "left_turn_aggressive", 7, {{true, 10}});  // in no plan
  auto plan = [&](const std::string& task, const std::string& bc) {
    json runs = json::array();
    runs.push_back(
        {{"dir", (dir / "runs" / "sac").string()}, {"method", "sac"}, {"task", task}, {"seed", 0}});
    for (int seed = 0; seed < 3; ++seed)
      runs.push_back(
          {{"dir", (dir / "runs" / bc).string()}, {"method", "bc"}, {"task", task}, {"seed", seed}});
    return json{{"runs", runs}};
  };
  std::filesystem::create_directories(dir / "plans");
  write_json_file((dir / "plans" / "aggressive.json").string(), plan("left_turn_aggressive", "bc_a"));
  write_json_file((dir / "plans" / "conservative.json").string(), plan("left_turn_conservative", "bc_c"));
  write_json_file((dir / "plan.json").string(), plan("left_turn_conservative", "bc_c"));  // the latest
  auto runs = find_runs({dir.string()});
  ASSERT_EQ(runs.size(), 4u);
  json report = build_report(runs, json::object(), paper_layout());
  std::map<std::pair<std::string, std::string>, int> cells;
  for (const auto& c : report["cells"]) cells[{c["task"], c["method"]}] = c["runs"];
  EXPECT_EQ(cells,
            (std::map<std::pair<std::string, std::string>, int>{{{"left_turn_aggressive", "bc"}, 1},
                                                                {{"left_turn_aggressive", "sac"}, 1},
                                                                {{"left_turn_conservative", "bc"}, 1},
                                                                {{"left_turn_conservative", "sac"}, 1}}));
}

TEST(Report, ResultsSiteTestsThePaperProtocolsPolicyAndPrintsBothIntervals) {
  // Two seeds of the value penalty: seed 1 has the better training score (best.json) but the
  // worse test result; the paper's protocol picks it all the same (never a test number).
  auto dir = testkit::scratch_dir("r");
  write_run(dir / "a", "value_penalty", "left_turn_aggressive", 0,
            {{true, 10}, {true, 12}, {true, 14}, {false, 40}});
  write_run(dir / "b", "value_penalty", "left_turn_aggressive", 1,
            {{true, 20}, {false, 3}, {false, 3}, {false, 3}});
  write_json_file((dir / "a" / "best.json").string(),
                  {{"step", 900}, {"episode", 30}, {"score", 0.2}, {"window", 20}});
  write_json_file((dir / "b" / "best.json").string(),
                  {{"step", 700}, {"episode", 25}, {"score", 0.6}, {"window", 20}});
  for (const char* run : {"a", "b"}) {
    json config = read_json_file((dir / run / "config.json").string());
    config["train"] = {{"steps", 1000}};
    write_json_file((dir / run / "config.json").string(), config);
  }
  auto runs = find_runs({dir.string()});
  ASSERT_EQ(runs.size(), 2u);
  json paper = json::parse(
      R"({"table2_success_rate_percent": {"value_penalty": {"left_turn_aggressive": 96}, "sac": {"roundabout": 74}}})");
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 500;
  json site = write_results_site(runs, paper, options);
  const json& cell = site["tables"]["table2_success_rate_percent"][0];
  EXPECT_EQ(cell["protocol"]["seed"], 1);
  EXPECT_EQ(cell["protocol"]["successes"], 1);
  // 1/4 with a Wilson 95% interval [4.56, 69.94] %; the mean over seeds (75 + 25) / 2.
  EXPECT_NEAR(cell["protocol"]["wilson95"][0].get<double>(), 4.5587, 1e-3);
  EXPECT_NEAR(cell["protocol"]["wilson95"][1].get<double>(), 69.9358, 1e-3);
  EXPECT_DOUBLE_EQ(cell["seeds_mean"].get<double>(), 50.0);
  std::string md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_NE(md.find("| Ours (value penalty) | 25 [5, 70] · 50.0 ["), std::string::npos) << md;
  EXPECT_NE(md.find("n=2 · **96** | not run · **–** |"), std::string::npos) << md;
  EXPECT_NE(md.find("| SAC | not run · **–** | not run · **–** | not run · **74** |"), std::string::npos)
      << md;
  // The claims' verdicts by the fixed rule: value penalty without a policy constraint run.
  EXPECT_NE(
      md.find(
          "| test success value_penalty >= policy_constraint | Left turn (A) | value_penalty [25.0, 75.0] | "
          "policy_constraint not run | not run | not run |"),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("Generated by `priorlab report X --site Y`"), std::string::npos);
  // Table 3 from the same policy's successful episodes (one: no sd) and from every seed's.
  EXPECT_NE(md.find("| Ours (value penalty) | 20.00 ± – · 14.00 ± 4.32 · **–** |"), std::string::npos) << md;
  EXPECT_TRUE(std::filesystem::exists(dir / "site" / "figures" / "fig4_learning_curves.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "site" / "results.json"));
}

// The site's layout is data: a made-up "paper" (two tasks, one table, one claim) renders through
// the same code as the paper's, and nothing of the paper's tasks, tables or methods shows.
TEST(Report, AMadeUpPaperRendersThroughTheSameSiteCode) {
  auto dir = testkit::scratch_dir("r");
  write_run(dir / "a", "slow", "north", 0, {{true, 10}, {false, 3}});   // 50%
  write_run(dir / "b", "slow", "north", 1, {{false, 10}, {false, 3}});  // 0%
  write_run(dir / "c", "fast", "north", 0, {{true, 5}, {true, 6}});     // 100%
  write_run(dir / "d", "fast", "north", 1, {{true, 5}, {true, 7}});     // 100%
  write_run(dir / "e", "fast", "south", 0, {{true, 5}, {false, 6}});    // 50%
  for (const char* run : {"a", "b", "c", "d", "e"}) {
    json config = read_json_file((dir / run / "config.json").string());
    config["train"] = {{"steps", 1000}};
    config["report"] = {{"paper_table", "gate_success"}};
    write_json_file((dir / run / "config.json").string(), config);
  }
  const json layout = json::parse(R"json({
    "title": "A made-up paper",
    "tasks": [{"key": "north", "title": "North gate"}, {"key": "south", "title": "South gate"}],
    "tables": [{"key": "gate_success", "title": "Table 1: success at the gates (%)",
                "rows": [{"key": "slow", "name": "Slow driver"}, {"key": "fast", "name": "Fast driver"}]}],
    "claims": {"success": [{"a": "fast", "b": "slow", "tasks": ["north"]}]}})json");
  const json paper = json::parse(R"({"gate_success": {"fast": {"north": 90, "south": 80}}})");
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y --layout made_up.json";
  options.resamples = 500;
  options.layout = layout;
  const json site = write_results_site(find_runs({dir.string()}), paper, options);
  EXPECT_EQ(site["layout"], layout);
  ASSERT_EQ(site["tables"]["gate_success"].size(), 3u);
  const std::string md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_EQ(md.rfind("# A made-up paper\n", 0), 0u) << md;
  EXPECT_NE(
      md.find("## Table 1: success at the gates (%)\n\n| method | North gate | South gate |\n|---|---|---|\n"
              "| Slow driver | 50 [9, 91] · 25.0 [0.0, 50.0] n=2 · **–** | not run · **–** |\n"
              "| Fast driver | 100 [34, 100] · 100.0 [100.0, 100.0] n=2 · **90** | "
              "50 [9, 91] · 50.0 [50.0, 50.0] n=1 · **80** |\n"),
      std::string::npos)
      << md;
  // Its one claim, on the task it names only: the seeds' intervals separate (both have two
  // seeds); the paper-protocol policies' Wilson intervals (2/2 against 1/2) overlap.
  EXPECT_NE(md.find("| test success fast > slow | North gate | fast [100.0, 100.0] | slow [0.0, 50.0] | "
                    "**supported** | inconclusive |"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("| test success fast > slow | South gate"), std::string::npos) << md;
  for (const char* paper_word :
       {"Left turn", "Roundabout", "Table 2", "Table 3", "Fig. 4", "Fig. 5", "value_penalty",
        "policy_constraint", "What the priors are", "Sample efficiency", "How the test episodes end"})
    EXPECT_EQ(md.find(paper_word), std::string::npos) << paper_word;
  // The page is results.json's alone: rendered again from the file, it is the same page.
  EXPECT_EQ(render_results_site(read_json_file((dir / "site" / "results.json").string())), md);
}

// A layout's mistakes are named by the file and the JSON pointer: a schema violation, and a claim
// naming a task the layout does not have.
TEST(Report, ABadLayoutIsNamedByItsPointer) {
  auto reason = [](const json& doc) {
    try {
      parse_site_layout(doc, "made_up.json");
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const json good = json::parse(R"({"tasks": [{"key": "north", "title": "North"}],
    "tables": [{"key": "t", "title": "T", "rows": [{"key": "fast", "name": "Fast"}]}]})");
  EXPECT_EQ(reason(good), "accepted");
  json bad = good;
  bad.erase("tasks");
  EXPECT_EQ(reason(bad).rfind("made_up.json: /", 0), 0u) << reason(bad);
  bad = good;
  bad["claims"] = {{"success", {{{"a", "fast"}, {"b", "fast"}, {"tasks", {"south"}}}}}};
  EXPECT_EQ(reason(bad), "made_up.json: /claims/success/0/tasks/0: \"south\" is not a task of the layout");
  bad = good;
  bad["tables"][0]["rows"][0]["colour"] = "red";
  EXPECT_NE(reason(bad).find("made_up.json: /tables/0/rows/0"), std::string::npos) << reason(bad);
  // The paper's own layout passes.
  EXPECT_EQ(reason(read_json_file(std::string(PRIORLAB_SOURCE_DIR) + "/experiments/paper/site.layout.json")),
            "accepted");
}

TEST(Report, PlotsAreWrittenAsPngAndSvg) {
  auto dir = testkit::scratch_dir("r");
  write_run(dir / "a", "random", "pendulum", 0, {{false, 10}});
  write_run(dir / "b", "random", "pendulum", 1, {{false, 10}});
  auto files = write_plots(find_runs({dir.string()}), (dir / "plots").string());
  ASSERT_EQ(files.size(), 2u);
  for (const auto& f : files) EXPECT_GT(std::filesystem::file_size(f), 1000u) << f;
  // With updates.csv, the KL to the prior and the multiplier are drawn beside the curves; the
  // data file holds the mean of the two runs' KL (1 and 3 at every step: 2).
  for (const char* run : {"a", "b"}) {
    std::ofstream(dir / run / "updates.csv") << "step,updates,wall_s,steps_per_s,kl,lambda\n"
                                             << "5,100,0.1,50," << (run[0] == 'a' ? 1 : 3) << ",0.01\n"
                                             << "10,200,0.1,50," << (run[0] == 'a' ? 1 : 3) << ",0.02\n";
  }
  files = write_plots(find_runs({dir.string()}), (dir / "plots").string(), 0.0);
  ASSERT_EQ(files.size(), 6u);
  for (const auto& f : files) EXPECT_GT(std::filesystem::file_size(f), 1000u) << f;
  EXPECT_TRUE(std::filesystem::exists(dir / "plots" / "kl_pendulum.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "plots" / "multiplier_pendulum.svg"));
  std::ifstream data(dir / "plots" / "kl_pendulum.dat");
  std::string line;
  std::getline(data, line);  // "# random (2 runs): ..."
  EXPECT_NE(line.find("2 runs"), std::string::npos) << line;
  std::getline(data, line);
  std::stringstream fields(line);
  double step = 0, mean = 0;
  fields >> step >> mean;
  EXPECT_DOUBLE_EQ(mean, 2.0);
}

namespace {
std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  for (std::string part; std::getline(ss, part, ',');) f.push_back(part);
  return f;
}
}  // namespace

// updates.csv: means over every `every` updates by hand, the header from the first row, and a
// resume that keeps the rows up to the checkpoint and continues the partial window.
TEST(Records, UpdatesCsvAveragesWindowsAndResumesThePartialOne) {
  auto dir = testkit::scratch_dir("updates_csv");
  const std::string path = (dir / "updates.csv").string();
  const std::string header =
      "step,updates,wall_s,steps_per_s,update_s,prior_s,observe_s,act_s,env_s,other_s,kl,lambda";
  json window;
  {
    UpdatesWriter w(path, 0, 2);
    w.add(1, {{"kl", 1.0}, {"lambda", 0.5}, {"updates", 1}});
    w.add(2, {{"kl", 3.0}, {"lambda", 1.5}});
    w.add(3, {});  // no update this step
    w.add(4, {{"kl", 10.0}});
    window = w.window_json();  // one update of the next window, as a checkpoint at step 4 saves it
    w.add(5, {{"kl", 20.0}, {"lambda", 7.0}});  // past the checkpoint: lost with the kill
  }
  auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], header);
  auto row = csv_fields(lines[1]);
  ASSERT_EQ(row.size(), 12u);
  EXPECT_EQ(row[0], "2");
  EXPECT_EQ(row[1], "2");
  EXPECT_GE(std::stod(row[2]), 0.0);                        // wall_s
  for (int i = 4; i < 10; ++i) EXPECT_EQ(row[i], "") << i;  // no time split given: empty
  EXPECT_DOUBLE_EQ(std::stod(row[10]), 2.0);                // (1 + 3) / 2
  EXPECT_DOUBLE_EQ(std::stod(row[11]), 1.0);                // (0.5 + 1.5) / 2
  row = csv_fields(lines[2]);
  EXPECT_EQ(row[0], "5");
  EXPECT_DOUBLE_EQ(std::stod(row[10]), 15.0);  // (10 + 20) / 2
  EXPECT_DOUBLE_EQ(std::stod(row[11]), 7.0);   // lambda only once in that window
  // Resume from the checkpoint at step 4: the row at step 5 goes, the window comes back.
  {
    UpdatesWriter w(path, 4, 2);
    w.restore_window(window);
    w.add(5, {{"kl", 30.0}, {"new_metric", 1.0}});
  }
  lines = lines_of(path);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], header);  // the header stays
  row = csv_fields(lines[2]);
  ASSERT_EQ(row.size(), 11u);  // lambda empty at the end of the line
  EXPECT_EQ(row[0], "5");
  EXPECT_EQ(row[1], "4");
  EXPECT_DOUBLE_EQ(std::stod(row[10]), 20.0);  // (10 + 30) / 2
}

// The time split: each row takes the source's parts once, other_s is the row's wall_s less the
// loop's three parts; a file written before the split (four leading columns) keeps its header
// when resumed, and its rows their width.
TEST(Records, UpdatesCsvWritesTheTimeSplitAndResumesOldHeadersAsTheyAre) {
  auto dir = testkit::scratch_dir("updates_csv_split");
  const std::string path = (dir / "updates.csv").string();
  int calls = 0;
  {
    UpdatesWriter w(path, 0, 1);
    w.set_time_split([&] {
      ++calls;
      return std::map<std::string, double>{
          {"update_s", 0.25}, {"prior_s", 0.125}, {"observe_s", 0.5}, {"act_s", 0.0625}, {"env_s", 0.03125}};
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    w.add(1, {{"kl", 1.0}});
    w.add(2, {{"kl", 2.0}});
  }
  EXPECT_EQ(calls, 2);  // once per row
  auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 3u);
  auto row = csv_fields(lines[1]);
  ASSERT_EQ(row.size(), 11u);
  const double wall = std::stod(row[2]);
  EXPECT_GE(wall, 0.02);
  EXPECT_DOUBLE_EQ(std::stod(row[4]), 0.25);
  EXPECT_DOUBLE_EQ(std::stod(row[5]), 0.125);
  EXPECT_DOUBLE_EQ(std::stod(row[6]), 0.5);
  EXPECT_DOUBLE_EQ(std::stod(row[7]), 0.0625);
  EXPECT_DOUBLE_EQ(std::stod(row[8]), 0.03125);
  EXPECT_NEAR(std::stod(row[9]), wall - 0.5 - 0.0625 - 0.03125, 1e-12);  // other_s
  EXPECT_DOUBLE_EQ(std::stod(row[10]), 1.0);

  // A file from before the split, resumed at step 2.
  std::ofstream(path) << "step,updates,wall_s,steps_per_s,kl\n1,1,0.5,2,1\n2,2,0.5,2,2\n3,3,0.5,2,3\n";
  {
    UpdatesWriter w(path, 2, 1);
    w.set_time_split([] { return std::map<std::string, double>{{"update_s", 1.0}}; });
    w.add(3, {{"kl", 7.0}});
  }
  lines = lines_of(path);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "step,updates,wall_s,steps_per_s,kl");
  EXPECT_EQ(lines[2], "2,2,0.5,2,2");
  row = csv_fields(lines[3]);
  ASSERT_EQ(row.size(), 5u);
  EXPECT_EQ(row[0], "3");
  EXPECT_DOUBLE_EQ(std::stod(row[4]), 7.0);
  EXPECT_TRUE(UpdatesWriter::is_timing_column("other_s"));
  EXPECT_FALSE(UpdatesWriter::is_timing_column("kl"));
}

// One seed a side is no interval: the seeds verdict says so instead of "supported" from two
// zero-width intervals; with two seeds a side that separate, the claim is supported.
TEST(Report, ASeedsVerdictNeedsTwoSeedsASide) {
  auto dir = testkit::scratch_dir("r");
  const std::vector<std::pair<bool, double>> good{{true, 10}, {true, 11}, {true, 12}, {true, 13}};
  const std::vector<std::pair<bool, double>> bad{{false, 40}, {false, 40}, {false, 40}, {true, 30}};
  // Training curves for the sample-efficiency claim: ours succeeds from step 2,000, SAC from 6,000.
  auto curve = [](const std::filesystem::path& run, int from) {
    json config = read_json_file((run / "config.json").string());
    config["train"] = {{"steps", 10000}};  // the budget the curves are drawn over
    write_json_file((run / "config.json").string(), config);
    std::ofstream out(run / "metrics.csv");
    out << MetricsWriter::header();
    for (int step = 1000, e = 1; step <= 10000; step += 1000, ++e)
      out << step << "," << e << ",1," << (step >= from) << ",100,1,"
          << (step >= from ? "success" : "collision") << "\n";
  };
  auto pair = [&](int seed) {
    write_run(dir / ("pc" + std::to_string(seed)), "policy_constraint", "left_turn_aggressive", seed, good);
    write_run(dir / ("sac" + std::to_string(seed)), "sac", "left_turn_aggressive", seed, bad);
    curve(dir / ("pc" + std::to_string(seed)), 2000);
    curve(dir / ("sac" + std::to_string(seed)), 6000);
  };
  pair(0);
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 200;
  write_results_site(find_runs({dir.string()}), json::object(), options);
  std::string md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_NE(md.find("| test success policy_constraint > sac | Left turn (A) | policy_constraint [100.0, "
                    "100.0] | sac [25.0, 25.0] | "
                    "too few seeds (n=1 vs 1) |"),
            std::string::npos)
      << md;
  // The sample-efficiency claim too (its bootstrap over one seed a side is an interval of width 0).
  auto claim_line = [&](const std::string& text) {
    auto at = md.find("| policy_constraint reaches SAC's final training success");
    return at == std::string::npos ? std::string("(no line)") : text.substr(at, text.find('\n', at) - at);
  };
  EXPECT_NE(claim_line(md).find("too few seeds (n=1 vs 1)"), std::string::npos) << claim_line(md);
  pair(1);
  write_results_site(find_runs({dir.string()}), json::object(), options);
  md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_NE(md.find("| sac [25.0, 25.0] | **supported** |"), std::string::npos) << md;
  EXPECT_EQ(claim_line(md).find("too few seeds"), std::string::npos) << claim_line(md);
  // Reading 2 of the sample-efficiency claim: these runs' rolling success column is 1 from their
  // first episode on, so SAC's curve is at its final value from its first point (step 1,000), as
  // ours is. Against SAC's budget ours needs 10%; against SAC's own first reach, 100%: not fewer
  // steps, so not supported (SampleEfficiencyByHand computes one where SAC gets there late).
  auto at2 = md.find("| policy_constraint reaches it in fewer steps than SAC itself first did (reading 2)");
  ASSERT_NE(at2, std::string::npos) << md;
  EXPECT_NE(claim_line(md).find("fraction 10% | – | **supported** |"), std::string::npos) << claim_line(md);
  EXPECT_NE(md.substr(at2, md.find('\n', at2) - at2).find("fraction 100% | – | inconclusive |"),
            std::string::npos)
      << md.substr(at2, md.find('\n', at2) - at2);

  // BC: two runs of one policy (one train key; the seeds only draw the test traffic) are test
  // draws, labelled so, and get no seeds verdict however their interval falls.
  for (int seed : {0, 1}) {
    const auto run = dir / ("bc" + std::to_string(seed));
    write_run(run, "bc", "left_turn_aggressive", seed, bad);
    update_stage_status(run.string(), "train", {{"status", "complete"}, {"key", "one-policy"}});
  }
  write_results_site(find_runs({dir.string()}), json::object(), options);
  md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_NE(md.find("25.0 [25.0, 25.0] n=2 test draws of 1 policy"), std::string::npos) << md;
  EXPECT_NE(md.find("| test success sac > bc | Left turn (A) | sac [25.0, 25.0] | bc [25.0, 25.0] | "
                    "– (bc: 2 test draws of one policy; judged by the paper protocol) | inconclusive |"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("sac > bc | Left turn (A) | sac [25.0, 25.0] | bc [25.0, 25.0] | inconclusive"),
            std::string::npos);
  // One draw of a policy fitted without environment steps (train.steps 1, as BC's config says) is
  // a draw too, not a seed: no "too few seeds", no seeds verdict.
  const auto lone = dir / "bc_roundabout";
  write_run(lone, "bc", "roundabout", 0, bad);
  json config = read_json_file((lone / "config.json").string());
  config["train"] = {{"steps", 1}};
  write_json_file((lone / "config.json").string(), config);
  write_run(dir / "sac_r0", "sac", "roundabout", 0, good);
  write_run(dir / "sac_r1", "sac", "roundabout", 1, good);
  write_results_site(find_runs({dir.string()}), json::object(), options);
  md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_NE(md.find("25.0 [25.0, 25.0] n=1 test draw of 1 policy"), std::string::npos) << md;
  EXPECT_NE(md.find("| test success sac > bc | Roundabout | sac [100.0, 100.0] | bc [25.0, 25.0] | "
                    "– (bc: 1 test draw of one policy; judged by the paper protocol) |"),
            std::string::npos)
      << md;
}

// A resumed run's train stage records only its last segment's start; its training time comes
// from updates.csv (the sum of the rows' wall_s), in the speed table and in the CPU-hours.
TEST(Report, SpeedAndCpuHoursCountEverySegmentOfAResumedRun) {
  auto dir = testkit::scratch_dir("r");
  write_run(dir / "runs" / "vp", "value_penalty", "left_turn_aggressive", 0, {{true, 10}});
  json provenance = read_json_file((dir / "runs" / "vp" / "provenance.json").string());
  provenance["host"] = "box";
  provenance["machine"] = {{"cpu", "Test CPU"}, {"cores", 4}};
  // The last segment: 100 s, two threads.
  provenance["stages"]["train"].update(
      {{"started", "2026-01-01T10:00:00Z"}, {"ended", "2026-01-01T10:01:40Z"}, {"threads", 2}});
  write_json_file((dir / "runs" / "vp" / "provenance.json").string(), provenance);
  // Three rows of 600, 1,200 and 1,800 s: 3,600 s for 7,200 steps, 2 steps/s; in updates after
  // the first row (the warm-up's): (1,080 + 1,710) / (1,200 + 1,800) = 93%.
  std::ofstream(dir / "runs" / "vp" / "updates.csv")
      << "step,updates,wall_s,steps_per_s,update_s\n"
      << "2400,100,600,4,10\n4800,200,1200,2,1080\n7200,300,1800,1.33,1710\n";
  // A prior stage record: 5 members, 10 s an epoch for all of them.
  json record = {
      {"kind", "prior"},
      {"key", "abc"},
      {"config", {{"prior", {{"name", "ensemble"}, {"members", 5}, {"epochs", 100}}}}},
      {"provenance",
       {{"host", "box"},
        {"stages",
         {{"prior",
           {{"started", "2026-01-01T09:00:00Z"},
            {"ended", "2026-01-01T09:16:40Z"},
            {"threads", 1},
            {"result", {{"fit_seconds", 1000.0}, {"seconds_per_epoch", 10.0}, {"train_frames", 6000}}}}}}}}}};
  std::filesystem::create_directories(dir / "stages" / "prior-abc");
  write_json_file((dir / "stages" / "prior-abc" / "record.json").string(), record);
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 100;
  options.stage_record_dirs = {(dir / "stages").string()};
  json site = write_results_site(find_runs({(dir / "runs").string()}), json::object(), options);
  ASSERT_EQ(site["speed"]["runs"].size(), 1u);
  EXPECT_DOUBLE_EQ(site["speed"]["runs"][0]["training_s"].get<double>(), 3600.0);
  EXPECT_DOUBLE_EQ(site["speed"]["runs"][0]["steps_per_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(site["speed"]["runs"][0]["update_share"].get<double>(), 0.93);
  EXPECT_DOUBLE_EQ(site["speed"]["priors"][0]["s_per_epoch_and_member"].get<double>(), 2.0);
  std::string md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_NE(
      md.find(
          "| value_penalty | left_turn_aggressive | 0 | box (Test CPU, 4 cores) | 2 | 1.00 | 2.0 | 93.0% |"),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("| ensemble abc | 500 | 6000 | 16.7 | 2.00 | 1 | box |"), std::string::npos) << md;
  // CPU-hours: 3,600 s x 2 threads of training (not the segment's 100 s) + 1,000 s of the prior.
  EXPECT_NE(md.find("**2.3 CPU-hours**"), std::string::npos) << md;
  EXPECT_NE(md.find("span 2026-01-01 09:00 to 2026-01-01 10:01 UTC"), std::string::npos) << md;
}

// A success curve starts where its rolling window is full: a first episode that succeeds reads
// as a 100% rate, which made a bootstrap resample "reach" SAC's final success at step 0.
TEST(Report, SuccessCurvesStartWhereTheRollingWindowIsFull) {
  auto dir = testkit::scratch_dir("r");
  std::ofstream(dir / "metrics.csv") << MetricsWriter::header() << "100,1,1,1,100,1,success\n"
                                     << "150,2,-1,0,50,0.5,collision\n"
                                     << "200,3,-1,0,50,0.333,collision\n"
                                     << "260,4,1,1,60,0.333,success\n";
  auto full = metrics_points(dir.string(), true, 3);
  ASSERT_EQ(full.size(), 2u);
  EXPECT_DOUBLE_EQ(full[0].first, 200.0);
  EXPECT_DOUBLE_EQ(full[0].second, 0.333);
  EXPECT_EQ(metrics_points(dir.string(), true).size(), 4u);
  EXPECT_EQ(metrics_points(dir.string(), true, 10).size(), 4u);  // never full: every point
  EXPECT_EQ(metrics_points(dir.string(), false, 3).size(), 4u);  // returns are per episode: all kept
  EXPECT_EQ(rolling_window_of({{"train", {{"rolling_window", 20}}}}), 20);
  EXPECT_EQ(rolling_window_of(json::object()), 1);
}

// The ledger's hand-written notes appear after the claims, as they are.
TEST(Report, TheLedgersNotesFollowTheClaims) {
  auto dir = testkit::scratch_dir("r");
  write_run(dir / "runs" / "a", "value_penalty", "left_turn_aggressive", 0, {{true, 10}});
  write_text_file((dir / "notes.md").string(), "### GAIL\n\nThe discriminator wins: D(policy) = 0.03.\n");
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 100;
  options.notes_files = {(dir / "nothere.md").string(), (dir / "notes.md").string()};
  write_results_site(find_runs({(dir / "runs").string()}), json::object(), options);
  std::string md = read_text_file((dir / "site" / "README.md").string());
  const auto claims = md.find("## The paper's claims"),
             why = md.find("## Why: where these runs and the paper differ"),
             text = md.find("### GAIL\n\nThe discriminator wins: D(policy) = 0.03."),
             diagnostics = md.find("## Training diagnostics");
  ASSERT_NE(why, std::string::npos) << md;
  ASSERT_NE(text, std::string::npos) << md;
  EXPECT_LT(claims, why);
  EXPECT_LT(why, text);
  EXPECT_LT(text, diagnostics);
  // Without notes, no such section.
  options.notes_files.clear();
  write_results_site(find_runs({(dir / "runs").string()}), json::object(), options);
  EXPECT_EQ(read_text_file((dir / "site" / "README.md").string()).find("## Why:"), std::string::npos);
}

// Two samples resampled apart: a = {1, 3} resamples to a mean of 1, 2 or 3 (1/4, 1/2, 1/4), so
// the difference from b = {0} spans [1, 3] and the ratio of {2, 4} to {2} spans [1, 2].
TEST(Report, TwoSampleIntervalByHand) {
  auto minus = [](double x, double y) { return x - y; };
  auto d = two_sample_ci({1, 3}, {0}, minus, 4000, 1);
  EXPECT_DOUBLE_EQ(d.first, 1.0);
  EXPECT_DOUBLE_EQ(d.second, 3.0);
  auto r = two_sample_ci(
      {2, 4}, {2}, [](double x, double y) { return x / y; }, 4000, 1);
  EXPECT_DOUBLE_EQ(r.first, 1.0);
  EXPECT_DOUBLE_EQ(r.second, 2.0);
  EXPECT_EQ(two_sample_ci({1, 3}, {0}, minus, 300, 5), two_sample_ci({1, 3}, {0}, minus, 300, 5));
  EXPECT_TRUE(std::isnan(two_sample_ci({}, {1}, minus).first));
}

// Table 3's claims per task against runs built so that each verdict is known:
// durations without spread make every interval a point.
TEST(Report, Table3ClaimsJudgeDurationsBandsCollisionsAndTheExpertsTime) {
  auto dir = testkit::scratch_dir("r");
  auto runs = [&](const std::string& method, const std::string& task,
                  const std::vector<std::pair<bool, double>>& episodes) {
    for (int seed : {0, 1})
      write_run(dir / "runs" / (method + "_" + task + std::to_string(seed)), method, task, seed, episodes);
  };
  runs("value_penalty", "left_turn_aggressive", {{true, 10}, {true, 10}, {true, 10}, {true, 10}});
  runs("value_penalty", "left_turn_conservative", {{true, 14.5}, {true, 14.5}});  // 4.5 s longer: in the band
  runs("policy_constraint", "left_turn_aggressive", {{true, 10}, {true, 10}});
  runs("policy_constraint", "left_turn_conservative", {{true, 18}, {true, 18}});  // 8 s longer: outside it
  runs("sac", "left_turn_aggressive", {{true, 8}, {true, 8}, {false, 3}, {false, 3}});  // half collide at 3 s
  runs("sac", "roundabout", {{true, 40}, {true, 40}});
  runs("value_penalty", "roundabout", {{true, 30}, {true, 30}});
  // The demonstrations of the aggressive left turn: two of 100 steps (10 s at the 0.1 s step).
  json record = {{"kind", "demos"},
                 {"key", "d1"},
                 {"config", {{"task", "left_turn_aggressive"}}},
                 {"episodes",
                  {{{"flow", 0}, {"length", 100}, {"success", true}},
                   {{"flow", 1}, {"length", 100}, {"success", true}}}}};
  std::filesystem::create_directories(dir / "stages" / "demos-d1");
  write_json_file((dir / "stages" / "demos-d1" / "record.json").string(), record);
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 200;
  options.stage_record_dirs = {(dir / "stages").string()};
  json paper = json::parse(R"({"table3_duration_seconds_mean_sd": {
      "value_penalty": {"left_turn_aggressive": [14.26, 1.24], "left_turn_conservative": [19.62, 2.05]}}})");
  write_results_site(find_runs({(dir / "runs").string()}), paper, options);
  const std::string md = read_text_file((dir / "site" / "README.md").string());
  auto line = [&](const std::string& start) {
    auto at = md.find(start);
    return at == std::string::npos ? std::string("(no line: " + start + ")")
                                   : md.substr(at, md.find('\n', at) - at);
  };
  EXPECT_EQ(line("| successful episodes: value_penalty's longer than sac's (Table 3) | Left turn (A)"),
            "| successful episodes: value_penalty's longer than sac's (Table 3) | Left turn (A) | "
            "value_penalty [10.00, 10.00] s | "
            "sac [8.00, 8.00] s | **supported** | **supported** |");
  EXPECT_EQ(
      line("| successful episodes: value_penalty's in Left turn (C) longer than in Left turn (A) by 4-5 s"),
      "| successful episodes: value_penalty's in Left turn (C) longer than in Left turn (A) by 4-5 s (Table "
      "3) | "
      "Left turn (C) vs Left turn (A) | difference [4.50, 4.50] s (paper protocol [4.50, 4.50] s) | paper "
      "5.36 s | "
      "**supported** | **supported** |");
  EXPECT_NE(
      line(
          "| successful episodes: policy_constraint's in Left turn (C) longer than in Left turn (A) by 4-5 s")
          .find("difference [8.00, 8.00] s (paper protocol [8.00, 8.00] s) | paper – | **contradicted** | "
                "**contradicted** |"),
      std::string::npos)
      << md;
  // In the roundabout the paper has SAC slower than ours.
  EXPECT_NE(line("| successful episodes: sac's longer than value_penalty's (Table 3) | Roundabout")
                .find("| **supported** | **supported** |"),
            std::string::npos)
      << md;
  // Ours in the expert's time: 10 s against the demonstrations' 10 s.
  EXPECT_EQ(line("| successful episodes: value_penalty's within 15% of the demonstrations' time (Table 3) | "
                 "Left turn (A)"),
            "| successful episodes: value_penalty's within 15% of the demonstrations' time (Table 3) | Left "
            "turn (A) | "
            "ratio [100, 100] % (paper protocol [100, 100] %) | demonstrations 10.00 s | **supported** | "
            "**supported** |");
  EXPECT_NE(
      md.find("Left turn (A) 10.00 ± 0.00 s (n=2); Left turn (C) not recorded; Roundabout not recorded."),
      std::string::npos)
      << md;
  // SAC's test episodes collide (half of them), ours' do not.
  EXPECT_NE(line("| test episodes ending in a collision: sac's share above value_penalty's | Left turn (A)")
                .find("| sac [50.0, 50.0] % | value_penalty [0.0, 0.0] % | **supported** |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Left turn (A) | SAC | 8 | 4 | 4 | 0 | 0 | 3.0 [3.0, 3.0] |"), std::string::npos) << md;
  // A claim with no runs on either side shows as not run rather than going missing.
  EXPECT_NE(
      md.find("| test success bc > gail | Roundabout | bc not run | gail not run | not run | not run |"),
      std::string::npos)
      << md;
}

// Tables 4 and 5's claims: each row at least the one below it, the gap between
// the table's ends wider in the roundabout than in the left turn (A), and each pair's probability
// of improvement over the tasks.
TEST(Report, AblationClaimsOrderTheRowsAndTheGapGrowsWithDifficulty) {
  auto dir = testkit::scratch_dir("r");
  const std::vector<std::pair<bool, double>> all{{true, 10}, {true, 10}}, none{{false, 3}, {false, 3}};
  auto runs = [&](const std::string& row, const std::string& task,
                  const std::vector<std::pair<bool, double>>& episodes) {
    for (int seed : {0, 1}) {
      const auto run = dir / "runs" / (row + "_" + task + std::to_string(seed));
      write_run(run, "value_penalty", task, seed, episodes);
      json config = read_json_file((run / "config.json").string());
      config["report"] = {{"paper_table", "table4_prior_uncertainty_success_percent"}, {"paper_row", row}};
      write_json_file((run / "config.json").string(), config);
    }
  };
  runs("ensemble", "left_turn_aggressive", all);
  runs("fixed_sigma", "left_turn_aggressive", all);  // no gap in the easy task
  runs("gaussian", "left_turn_aggressive", none);    // below fixed_sigma: contradicted
  runs("ensemble", "roundabout", all);
  runs("fixed_sigma", "roundabout", none);  // a gap of 100 points in the hard one
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 200;
  json paper = json::parse(R"({"table4_prior_uncertainty_success_percent": {
      "fixed_sigma": {"left_turn_aggressive": 90, "roundabout": 66}, "ensemble": {"left_turn_aggressive": 96, "roundabout": 84}}})");
  write_results_site(find_runs({(dir / "runs").string()}), paper, options);
  const std::string md = read_text_file((dir / "site" / "README.md").string());
  // By the paper protocol, 0 of 2 test episodes against 2 of 2: Wilson intervals [0, 66] and [34, 100]
  // overlap.
  EXPECT_NE(
      md.find("| test success (Table 4) gaussian >= fixed_sigma | Left turn (A) | gaussian [0.0, 0.0] | "
              "fixed_sigma [100.0, 100.0] | **contradicted** | supported (not contradicted) |"),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("| test success (Table 4) ensemble >= gaussian | Roundabout | ensemble [100.0, 100.0] | "
                    "gaussian not run | "
                    "not run | not run |"),
            std::string::npos)
      << md;
  EXPECT_NE(
      md.find(
          "| Table 4: ensemble minus fixed_sigma wider in Roundabout than in Left turn (A) | "
          "Roundabout vs "
          "Left turn (A) | difference of differences [100.0, 100.0] points (paper protocol [100.0, 100.0] "
          "points) | "
          "paper 12 points | **supported** | **supported** |"),
      std::string::npos)
      << md;
  // P(ensemble > fixed_sigma): a tie in the left turn (1/2), always in the roundabout (1): 0.75.
  EXPECT_NE(md.find("| Table 4 | ensemble | fixed_sigma | 2 | 0.75 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| Table 5 | 40 | 10 | 0 | not run | – |"), std::string::npos) << md;
}

// Table 4's policy+model row and Table 5's 40 row are the main table's value penalty (the paper
// layout's runs_of): its runs fill those cells and curves, a run of the row's own under the same
// train key counts once, and the other rows keep only their own.
TEST(Report, AblationRowsThatAreTheMainTablesRunsTakeThem) {
  auto dir = testkit::scratch_dir("r");
  for (int seed : {0, 1})
    write_run(dir / "runs" / ("vp-key" + std::to_string(seed)), "value_penalty", "roundabout", seed,
              {{true, 10}, {seed == 0, 10}});
  // The 40 row's own run of seed 0: the same train key as the main table's.
  const auto own = dir / "runs" / "demos40-key0";
  write_run(own, "demos_40", "roundabout", 0, {{true, 10}, {true, 10}});
  json config = read_json_file((own / "config.json").string());
  config["report"] = {{"paper_table", "table5_demo_count_success_percent"}, {"paper_row", "40"}};
  write_json_file((own / "config.json").string(), config);
  update_stage_status(own.string(), "train", {{"status", "complete"}, {"key", "k-vp-key0"}});
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 100;
  json site = write_results_site(find_runs({(dir / "runs").string()}), json::object(), options);
  auto cell = [&](const std::string& table, const std::string& row) {
    for (const auto& c : site["tables"][table])
      if (c["row"] == row && c["task"] == "roundabout") return c;
    return json();
  };
  const json ensemble = cell("table4_prior_uncertainty_success_percent", "ensemble");
  ASSERT_FALSE(ensemble.is_null()) << site["tables"].dump();
  EXPECT_EQ(ensemble["seeds"].size(), 2u) << ensemble.dump();
  EXPECT_DOUBLE_EQ(ensemble["seeds_mean"].get<double>(), 75.0) << ensemble.dump();  // 100 and 50
  const json forty = cell("table5_demo_count_success_percent", "40");
  ASSERT_FALSE(forty.is_null());
  EXPECT_EQ(forty["seeds"].size(), 2u) << forty.dump();  // its own seed 0 once, the main table's seed 1
  EXPECT_DOUBLE_EQ(forty["seeds_mean"].get<double>(), 75.0) << forty.dump();  // its own 100, seed 1's 50
  EXPECT_TRUE(cell("table4_prior_uncertainty_success_percent", "gaussian").is_null());
}

// "What the priors are": a probe the ledger keeps (tools/probe_priors' JSON) becomes one table
// row per prior and one figure per task.
TEST(Report, PriorProbesBecomeATableAndAFigurePerTask) {
  auto dir = testkit::scratch_dir("r");
  write_run(dir / "runs" / "a", "value_penalty", "left_turn_aggressive", 0, {{true, 10}});
  auto summary = [](double speed, double lane) {
    return json{{"frames", 10},
                {"dims",
                 {{{"action", "target_speed_mps"}, {"std_mean", speed}},
                  {{"action", "lane_change"}, {"std_mean", lane}}}}};
  };
  auto along = [](double v) { return json{{"along_episodes", {v, v, v}}, {"episodes_running", {2, 2, 1}}}; };
  json probe = {{"task", "left_turn_aggressive"},
                {"command", "tools/probe_priors left_turn_aggressive ..."},
                {"rules", json::object()},
                {"state_sets", json::array()},
                {"heldout", {{"nll", {{"ensemble", -1.0}, {"gaussian", -0.5}, {"fixed_sigma", 0.25}}}}}};
  // The refit's curves as prior_probe --heldout-curves gives them.
  auto member = [](int m, json train, json held, int best_epoch, double best) {
    return json{{"member", m},
                {"train_nll", std::move(train)},
                {"heldout_nll", std::move(held)},
                {"best_epoch", best_epoch},
                {"best_heldout_nll", best}};
  };
  probe["heldout"]["train_demos"] = 36;
  probe["heldout"]["curves"]["members"] = {member(0, {-1.0, -1.5, -2.0}, {-0.5, -0.8, 0.25}, 2, -0.8),
                                           member(1, {-1.1, -1.6, -2.5}, {-0.7, -0.6, 1.5}, 1, -0.7)};
  json own = {{"name", "own_driver"},
              {"demonstrator", "left_turn_aggressive"},
              {"episodes", json::array({1, 2})},
              {"rules", json::object()}},
       off = {{"name", "conservative_driver"},
              {"demonstrator", "left_turn_conservative"},
              {"episodes", json::array({1, 2})},
              {"rules", json::object()}};
  const std::map<std::string, std::array<double, 3>> speed = {
      {"ensemble", {0.1, 0.11, 0.15}}, {"gaussian", {0.1, 0.1, 0.12}}, {"fixed_sigma", {0.2, 0.2, 0.2}}};
  for (const auto& [rule, s] : speed) {
    probe["rules"][rule] = {{"demo_states", summary(s[0], 0.2)}};
    own["rules"][rule] = along(s[1]);
    own["rules"][rule]["states"] = summary(s[1], 0.2);
    off["rules"][rule] = along(s[2]);
    off["rules"][rule]["states"] = summary(s[2], 0.2);
  }
  probe["state_sets"] = {own, off};
  std::filesystem::create_directories(dir / "priors");
  write_json_file((dir / "priors" / "left_turn_aggressive.json").string(), probe);
  SiteOptions options;
  options.dir = (dir / "site").string();
  options.command = "priorlab report X --site Y";
  options.resamples = 100;
  options.probe_files = {(dir / "priors" / "left_turn_aggressive.json").string()};
  write_results_site(find_runs({(dir / "runs").string()}), json::object(), options);
  const std::string md = read_text_file((dir / "site" / "README.md").string());
  EXPECT_NE(md.find("| Left turn (A) | ensemble | 0.100 / 0.200 | 0.110 / 0.200 | 0.150 / 0.200 | 1.50 / "
                    "1.00 | -1.000 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Left turn (A) | fixed_sigma | 0.200 / 0.200 | 0.200 / 0.200 | 0.200 / 0.200 | 1.00 / "
                    "1.00 | 0.250 |"),
            std::string::npos)
      << md;
  EXPECT_TRUE(std::filesystem::exists(dir / "site" / "figures" / "priors_left_turn_aggressive.png"));
  EXPECT_GT(std::filesystem::file_size(dir / "site" / "figures" / "priors_left_turn_aggressive.png"), 1000u);
  // The refit's curves: a figure, and where its members' held-out NLL bottoms out against the
  // fit's last epoch, as ranges over the members.
  EXPECT_GT(std::filesystem::file_size(dir / "site" / "figures" / "priors_left_turn_aggressive_refit.png"),
            1000u);
  EXPECT_NE(
      md.find("Left turn (A), the held-out refit's 2 members: their held-out NLL is lowest at epoch 1-2 "
              "(-0.800 to -0.700); at the fit's last epoch, 3, it is 0.250 to 1.500, against a train NLL "
              "of -2.500 to -2.000"),
      std::string::npos)
      << md;
  // Without probes the section says so.
  options.probe_files.clear();
  write_results_site(find_runs({(dir / "runs").string()}), json::object(), options);
  EXPECT_NE(read_text_file((dir / "site" / "README.md").string()).find("No probe is recorded yet"),
            std::string::npos);
}
