// Stages and their keys: shared stages appear once; keys follow the config that matters.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>

#include <unistd.h>

#include "core/host_seeds.h"
#include "experiment/plan.h"
#include "host_fixture.h"
#include "records/checksums.h"
#include "records/ledger.h"
#include "stages/stage.h"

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
// A run of the paper's shape (demonstrations, a prior, an actor-critic) for the stage graph alone:
// make_plan creates no components, so these need no plugins.
RunSpec shared_stage_run(int index, int seed) {
  RunSpec run;
  run.index = index;
  run.label = "seed=" + std::to_string(seed);
  run.config = {{"seed", seed},
                {"device", "cpu"},
                {"env", {{"name", "left_turn"}}},
                {"demos", {{"demonstrator", {{"name", "scripted"}}}, {"count", 40}}},
                {"prior", {{"name", "ensemble"}}},
                {"train", {{"agent", {{"name", "actor_critic"}}}, {"steps", 10}}},
                {"eval", {{"episodes", 5}}}};
  return run;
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
                          "sweep": {"grid": {"seed": [0, 1, 2]}}})",
                   dir);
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
  for (int seed = 0; seed < 3; ++seed) m.runs.push_back(shared_stage_run(seed, seed));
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

namespace {
Plan paper_plan(PluginRegistry& registry, const std::string& manifest, const std::filesystem::path& out,
                const std::vector<std::string>& sets = {}) {
  std::string file = std::string(PRIORLAB_TEST_SOURCE_DIR) + "/experiments/paper/" + manifest + ".json";
  std::vector<ManifestProblem> problems;
  Manifest m = load_manifest(file, sets, registry, &problems);
  for (const auto& p : problems) ADD_FAILURE() << p.line();
  return make_plan(m, out.string());
}
// The train stage of each run, by (method, seed).
std::map<std::pair<std::string, int>, const Stage*> train_stages(const Plan& p) {
  std::map<std::pair<std::string, int>, const Stage*> out;
  for (const auto& s : p.stages)
    if (s.kind == StageKind::train)
      for (int r : s.runs) out[{p.runs[r].config["method"], p.runs[r].config["seed"]}] = &s;
  return out;
}
bool reads(const Plan& p, const Stage& s, StageKind kind) {
  for (int in : s.inputs)
    if (p.stages[in].kind == kind) return true;
  return false;
}
}  // namespace

TEST(Plan, PaperManifestsDoOnlyTheWorkThePaperDid) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  auto out = testkit::scratch_dir("p") / "paper";
  for (const char* manifest :
       {"main_left_turn_aggressive", "main_left_turn_conservative", "main_roundabout"}) {
    SCOPED_TRACE(manifest);
    Plan p = paper_plan(r, manifest, out);
    auto trains = train_stages(p);
    ASSERT_EQ(trains.size(), 60u);
    // One ensemble fitted (on the 40 demonstrations), read by ours and BC only.
    EXPECT_EQ(count(p, StageKind::prior), 1);
    for (const auto& [run, s] : trains) {
      bool prior_user = run.first == "value_penalty" || run.first == "policy_constraint" || run.first == "bc";
      EXPECT_EQ(reads(p, *s, StageKind::prior), prior_user) << run.first;
      // GAIL reads demonstrations (its expert samples), SAC and PPO nothing.
      EXPECT_EQ(reads(p, *s, StageKind::demos), prior_user || run.first == "gail") << run.first;
    }
    // BC is one policy per task: the prior's mean does not depend on the seed, so every seed's
    // train stage has one key; each seed's run draws its own test episodes in its own folder.
    EXPECT_EQ(trains.at({"bc", 0})->key, trains.at({"bc", 9})->key);
    EXPECT_NE(trains.at({"bc", 0})->dir, trains.at({"bc", 9})->dir);
    EXPECT_EQ(trains.at({"bc", 0})->runs.size(), 1u);
    EXPECT_NE(trains.at({"sac", 0}), trains.at({"sac", 1}));
    EXPECT_EQ(count(p, StageKind::train), 60);
    std::set<std::string> bc_evals;
    for (const auto& st : p.stages)
      if (st.kind == StageKind::eval && p.runs[st.runs.front()].config["method"] == "bc")
        bc_evals.insert(st.key);
    EXPECT_EQ(bc_evals.size(), 10u) << "one test draw per seed";
    EXPECT_EQ(p.out_dir, std::filesystem::absolute(out).lexically_normal().string());
  }
  // SAC and PPO are one experiment for both left turns: the same train keys, so the shared
  // output folder computes them once; ours, GAIL and BC differ by their demonstrations.
  Plan plan_a = paper_plan(r, "main_left_turn_aggressive", out);
  Plan plan_c = paper_plan(r, "main_left_turn_conservative", out);
  auto aggressive = train_stages(plan_a), conservative = train_stages(plan_c);
  for (int seed : {0, 5}) {
    for (const char* method : {"sac", "ppo"})
      EXPECT_EQ(aggressive.at({method, seed})->dir, conservative.at({method, seed})->dir) << method;
    for (const char* method : {"value_penalty", "policy_constraint", "gail", "bc"})
      EXPECT_NE(aggressive.at({method, seed})->key, conservative.at({method, seed})->key) << method;
  }
}

// The stage keys of the paper's left turn (aggressive) as the reproduction sweep computed them
// (results/paper): a change to the planner, the schemas' defaults
// or the manifests that moves one of these orphans every recorded run of the ledger, so it must
// come with a migration of the ledger (and this test changes with it, on purpose).
TEST(Plan, PaperStageKeysOfTheReproductionStayFixed) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  Plan p = paper_plan(r, "main_left_turn_aggressive", testkit::scratch_dir("keys") / "paper");
  std::set<std::string> keys;
  for (const auto& s : p.stages) keys.insert(std::string(to_string(s.kind)) + "-" + s.key);
  for (const char* key : {"demos-a79b627cb9556a6a", "prior-e68f5a7220cd5844", "demos-5c640dc9c1a33fa1",
                          "train-d444de5e6950d275", "train-7e5fa09d4393fde4", "train-07e35968e3d5d0f8",
                          "train-6367ad3189674694", "train-ae5c0683cd0c31d5", "train-9fcf02e8a4ae470c",
                          "train-e6e002cd73feb6cf", "train-651a2df5586291f6"})
    EXPECT_TRUE(keys.count(key)) << key << " is no longer planned";
}

// Stage keys cover every input that changes a stage's bytes (docs/portability.md): the kernels, the encoder
// backend, and the seed that draws an unseeded run's test episodes; not what changes no byte
// (the byte-patch kernels, the thread count in native mode, videos). Perturbed one at a time.
TEST(Plan, KeysCoverTheKernelsTheBackendAndTheTestDrawsSeed) {
  Manifest m;
  m.file = "x.json";
  m.document = {{"name", "keys"}};
  auto plan_with = [&](const std::function<void(RunSpec&)>& change) {
    Manifest one = m;
    RunSpec run = shared_stage_run(0, 0);
    change(run);
    one.runs = {run};
    return make_plan(one, (testkit::scratch_dir("keys") / "out").string(), "none");
  };
  auto key = [](const Plan& p, StageKind k) {
    for (const auto& s : p.stages)
      if (s.kind == k) return s.key;
    return std::string();
  };
  const Plan base = plan_with([](RunSpec&) {});
  // The defaults are the keys of before (no field for them): the recorded runs keep their keys.
  const Plan defaults = plan_with([](RunSpec& r) {
    r.config["kernels"] = "native";
    r.config["encoder_backend"] = "onednn";
    r.config["byte_patches"] = "vectorised";
  });
  for (StageKind k : {StageKind::demos, StageKind::prior, StageKind::train, StageKind::eval})
    EXPECT_EQ(key(base, k), key(defaults, k)) << to_string(k);
  for (const char* setting : {"kernels=portable", "encoder_backend=torch"}) {
    SCOPED_TRACE(setting);
    const std::string name = std::string(setting).substr(0, std::string(setting).find('='));
    const std::string value = std::string(setting).substr(name.size() + 1);
    const Plan changed = plan_with([&](RunSpec& r) { r.config[name] = value; });
    EXPECT_EQ(key(base, StageKind::demos), key(changed, StageKind::demos));  // the demonstrator's driving
    EXPECT_NE(key(base, StageKind::prior), key(changed, StageKind::prior));
    EXPECT_NE(key(base, StageKind::train), key(changed, StageKind::train));
    EXPECT_NE(key(base, StageKind::eval), key(changed, StageKind::eval));
  }
  for (const std::function<void(RunSpec&)>& same : std::vector<std::function<void(RunSpec&)>>{
           [](RunSpec& r) { r.config["byte_patches"] = "scalar"; },
           [](RunSpec& r) { r.config["threads"] = 2; }, [](RunSpec& r) { r.config["eval"]["videos"] = 2; }}) {
    const Plan p = plan_with(same);
    for (StageKind k : {StageKind::prior, StageKind::train, StageKind::eval})
      EXPECT_EQ(key(base, k), key(p, k)) << to_string(k);
  }
  // An unseeded run (BC): the seed is in no train key, so the eval key holds it.
  auto unseeded = [&](int seed) {
    return plan_with([&](RunSpec& r) {
      r.seeded = false;
      r.config["seed"] = seed;
    });
  };
  EXPECT_EQ(key(unseeded(0), StageKind::train), key(unseeded(3), StageKind::train));
  EXPECT_NE(key(unseeded(0), StageKind::eval), key(unseeded(3), StageKind::eval));
  EXPECT_EQ(
      key(unseeded(0), StageKind::eval),
      stable_hash(eval_stage_config(unseeded(0).runs[0].config, key(unseeded(0), StageKind::train), false)));
  // A seeded run's eval key is what it was: the seed reaches it through the train key.
  EXPECT_NE(key(base, StageKind::eval),
            key(plan_with([](RunSpec& r) { r.config["seed"] = 1; }), StageKind::eval));
  EXPECT_EQ(key(base, StageKind::eval), stable_hash(json{{"eval", base.runs[0].config["eval"]},
                                                         {"train_key", key(base, StageKind::train)}}));
}

// The prior's seed is a host key (the manifest schema's, not the prior plugin's): the resolved
// block keeps it beside the plugin's keys (0 when not given, so the pinned keys above hold), a
// new seed is a new prior stage, the plugin is built without it, and a bad one is a manifest error.
TEST(Plan, ThePriorSeedIsTheHostsKey) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  const LoadedComponent* ensemble = r.find(ComponentKind::prior, "ensemble");
  ASSERT_NE(ensemble, nullptr);
  EXPECT_FALSE(ensemble->schema.document().at("properties").contains("seed"));
  auto out = testkit::scratch_dir("seedkey") / "paper";
  Plan plain = paper_plan(r, "main_left_turn_aggressive", out);
  Plan three = paper_plan(r, "main_left_turn_aggressive", out, {"prior.seed=3"});
  auto prior_of = [](const Plan& p) {
    for (const auto& s : p.stages)
      if (s.kind == StageKind::prior) return s;
    return Stage{};
  };
  EXPECT_EQ(prior_of(plain).config["prior"]["seed"], 0);
  EXPECT_EQ(prior_of(three).config["prior"]["seed"], 3);
  EXPECT_EQ(prior_of(three).config["prior"]["members"], 5);
  EXPECT_NE(prior_of(plain).key, prior_of(three).key);
  EXPECT_EQ(prior_plugin_block(prior_of(three).config["prior"]).count("seed"), 0u);
  EXPECT_EQ(prior_fit_seed(prior_of(three).config["prior"]), mix_seed(3, seeds::prior));
  std::string file =
      std::string(PRIORLAB_TEST_SOURCE_DIR) + "/experiments/paper/main_left_turn_aggressive.json";
  std::vector<ManifestProblem> problems;
  load_manifest(file, {"prior.seed=-1"}, r, &problems);
  ASSERT_FALSE(problems.empty());
  EXPECT_EQ(problems[0].pointer, "/prior/seed") << problems[0].line();
}

TEST(Plan, PaperManifestsShareOneOutputFolderByDefault) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  Plan a = paper_plan(r, "main_left_turn_aggressive", "");
  Plan t = paper_plan(r, "table5_left_turn_aggressive", "");
  EXPECT_EQ(a.out_dir, (std::filesystem::current_path() / "runs" / "paper").string());
  EXPECT_EQ(a.out_dir, t.out_dir);
  // Table 5's 40-demonstration row is Table 2's value penalty, which the results page takes
  // (site.layout.json, runs_of): the manifest lists only the 10 and 20, so that nothing of
  // Table 2's is trained again under another run folder's name.
  std::set<std::string> priors_a, priors_t;
  for (const auto& s : a.stages)
    if (s.kind == StageKind::prior) priors_a.insert(s.key);
  for (const auto& s : t.stages)
    if (s.kind == StageKind::prior) priors_t.insert(s.key);
  EXPECT_EQ(priors_t.size(), 2u);
  EXPECT_EQ(priors_t.count(*priors_a.begin()), 0u);
  std::set<std::string> main_keys;
  for (const auto& s : a.stages)
    if (s.kind == StageKind::train) main_keys.insert(s.key);
  for (const char* table : {"table4_", "table5_"}) {
    Plan p = paper_plan(r, std::string(table) + "left_turn_aggressive", "");
    for (const auto& s : p.stages)
      if (s.kind == StageKind::train) {
        EXPECT_EQ(main_keys.count(s.key), 0u) << table << " trains " << s.dir;
      }
  }
}

TEST(Plan, AnAgentThatNeedsAPriorWithoutOneIsAManifestError) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  auto dir = testkit::scratch_dir("p");
  std::string file = (dir / "m.json").string();
  std::ofstream(file) << R"({"name": "t", "env": "pendulum", "train": {"agent": "bc"}})";
  std::vector<ManifestProblem> problems;
  load_manifest(file, {}, r, &problems);
  ASSERT_FALSE(problems.empty());
  EXPECT_EQ(problems[0].pointer, "/prior");
  EXPECT_NE(problems[0].message.find("agent 'bc' needs an expert prior"), std::string::npos)
      << problems[0].line();
}

// Runners of disjoint parts of one sweep into one folder (the reproduction's way: one runner per
// method and seed) each write plans/<name>.json: it keeps the union of their runs, renumbered,
// so that `report OUT` and `ledger add OUT` see every run, not the last runner's alone.
TEST(Plan, PlansOfDisjointPartsOfASweepAreKeptTogether) {
  auto plan_for = [](const std::vector<int>& seeds, const std::filesystem::path& out) {
    Manifest m;
    m.file = "x.json";
    m.document = {{"name", "parts"}};
    for (int seed : seeds) m.runs.push_back(shared_stage_run(static_cast<int>(m.runs.size()), seed));
    return make_plan(m, out.string());
  };
  auto dir = testkit::scratch_dir("parts");
  const auto out = dir / "out";
  Plan first = plan_for({0}, out), second = plan_for({1, 2}, out), whole = plan_for({0, 1, 2}, out);
  write_plan(first);
  write_plan(second);
  const json kept = read_json_file((out / "plans" / "parts.json").string());
  // Every run of both, each with the stage folders its own plan gave it; indices consistent.
  auto stage_dirs_of = [](const json& doc, const json& run) {
    std::set<std::string> dirs;
    for (const auto& i : run["stages"])
      dirs.insert(doc["stages"][i.get<std::size_t>()]["dir"].get<std::string>());
    return dirs;
  };
  ASSERT_EQ(kept["runs"].size(), 3u);
  std::map<std::string, std::set<std::string>> expected;
  for (const Plan* p : {&first, &second}) {
    const json doc = p->to_json();
    for (const auto& run : doc["runs"]) expected[run["dir"]] = stage_dirs_of(doc, run);
  }
  for (std::size_t r = 0; r < kept["runs"].size(); ++r) {
    const json& run = kept["runs"][r];
    EXPECT_EQ(run["index"], r);
    EXPECT_EQ(stage_dirs_of(kept, run), expected[run["dir"]]) << run["dir"];
    for (const auto& i : run["stages"]) {
      const json& users = kept["stages"][i.get<std::size_t>()]["runs"];
      EXPECT_NE(std::find(users.begin(), users.end(), json(r)), users.end()) << "stage " << i << " run " << r;
    }
  }
  // The shared demonstrations and prior once, used by all three runs; 3 trains and evals.
  std::map<std::string, int> kinds;
  for (const auto& st : kept["stages"]) {
    ++kinds[st["kind"].get<std::string>()];
    for (const auto& i : st["inputs"]) EXPECT_LT(i.get<std::size_t>(), kept["stages"].size());
    if (st["kind"] == "demos") {
      EXPECT_EQ(st["runs"].size(), 3u);
    }
  }
  EXPECT_EQ(kinds, (std::map<std::string, int>{{"demos", 1}, {"prior", 1}, {"train", 3}, {"eval", 3}}));
  // The whole sweep afterwards is the whole sweep: nothing listed twice.
  write_plan(whole);
  const json again = read_json_file((out / "plans" / "parts.json").string());
  EXPECT_EQ(again["runs"].size(), 3u);
  EXPECT_EQ(again["stages"].size(), 8u);
  EXPECT_EQ(again, whole.to_json());
  // plan.json stays the latest runner's own plan.
  EXPECT_EQ(read_json_file((out / "plan.json").string()), whole.to_json());
}

// Every test episode's dynamics survive `ledger add`'s compaction of eval.json: the
// gzip CSV reads back each episode's series at six significant digits, whatever its length, and
// the same eval.json gives the same bytes (zlib's header has no time stamp).
TEST(Ledger, EveryTestEpisodesDynamicsAreKeptCompressedAndReadBack) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("priorlab_dyn_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  json eval = {{"episodes", json::array()}};
  for (int i = 0; i < 3; ++i) {
    json speed = json::array(), accel = json::array();
    for (int t = 0; t <= 10 * i + 4; ++t) {
      speed.push_back(0.1 * t + 1.0 / 3.0 + i);
      accel.push_back(-2.0 * t / 7.0);
    }
    eval["episodes"].push_back({{"index", i},
                                {"flow", 10 + i},
                                {"success", i != 1},
                                {"dynamics", {{"speed", speed}, {"accel", accel}}}});
  }
  eval["episodes"].push_back({{"index", 3}, {"flow", 13}, {"success", false}});  // none recorded
  write_ledger_dynamics(eval, (dir / "a" / kDynamicsFile).string());
  write_ledger_dynamics(eval, (dir / "b" / kDynamicsFile).string());
  auto bytes = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(dir / "a" / kDynamicsFile), bytes(dir / "b" / kDynamicsFile));
  EXPECT_EQ(bytes(dir / "a" / kDynamicsFile).substr(0, 2), std::string("\x1f\x8b")) << "gzip";
  const json back = read_ledger_dynamics((dir / "a").string());
  ASSERT_EQ(back.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i]["index"], i);
    EXPECT_EQ(back[i]["flow"], 10 + i);
    for (const char* name : {"speed", "accel"}) {
      const json& want = eval["episodes"][i]["dynamics"][name];
      const json& got = back[i]["dynamics"][name];
      ASSERT_EQ(got.size(), want.size()) << name;
      for (std::size_t t = 0; t < want.size(); ++t)
        EXPECT_NEAR(got[t].get<double>(), want[t].get<double>(),
                    1e-5 * std::max(1.0, std::fabs(want[t].get<double>())));
    }
  }
  // Nothing recorded: no file, and reading one that is not there names it.
  write_ledger_dynamics({{"episodes", {{{"index", 0}}}}}, (dir / "none.csv.gz").string());
  EXPECT_FALSE(fs::exists(dir / "none.csv.gz"));
  try {
    read_ledger_dynamics((dir / "nowhere").string());
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(kDynamicsFile), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// The results ledger of the reproduction under the keys of now: every recorded run is planned as
// done by the paper's manifests, none to run again. Its two BC records are one
// policy (one train key) with two test draws (eval keys that differ by the seed), which format 2
// keys; a copy put back to format 1 (their eval keys of before, one for both, and no ledger.json)
// is refused by plan, naming the migration, and `ledger_migrate` brings it back to the committed
// records byte for byte.
TEST(Plan, TheReproductionLedgerIsDoneUnderTheKeysOfNowAndItsMigrationIsExact) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  namespace fs = std::filesystem;
  const fs::path committed = fs::path(PRIORLAB_TEST_SOURCE_DIR) / "results" / "paper";
  // The ledger's run folders that a paper manifest's plan (a main table's or an ablation's, any
  // of the three columns; SAC and PPO are shared by the two left turns; the held-out refits that
  // the page's "What the priors are" reads, each with its BC test) holds as done.
  std::vector<std::string> manifests;
  for (const char* table : {"main_", "table4_", "table5_", "prior_heldout_"})
    for (const char* task : {"left_turn_aggressive", "left_turn_conservative", "roundabout"})
      manifests.push_back(std::string(PRIORLAB_TEST_SOURCE_DIR) + "/experiments/paper/" + table + task +
                          ".json");
  auto recorded_done = [&](const fs::path& ledger) {
    std::set<std::string> done;
    for (const std::string& file : manifests) {
      std::vector<ManifestProblem> problems;
      Manifest m = load_manifest(file, {}, r, &problems);
      for (const auto& p : problems) ADD_FAILURE() << p.line();
      Plan p = make_plan(m, (testkit::scratch_dir("ledger-plan") / "out").string(), ledger.string());
      for (std::size_t run = 0; run < p.runs.size(); ++run) {
        const std::string folder = fs::path(p.run_dirs[run]).filename().string();
        if (!fs::exists(ledger / "runs" / folder)) continue;
        bool all = true;
        // Its train and eval stages (demonstrations and the prior are shared with seeds not run yet).
        for (const auto& s : p.stages)
          if ((s.kind == StageKind::train || s.kind == StageKind::eval) &&
              std::find(s.runs.begin(), s.runs.end(), static_cast<int>(run)) != s.runs.end())
            all = all && s.state == StageState::recorded;
        EXPECT_TRUE(all) << folder << " would run again";
        if (all) done.insert(folder);
      }
    }
    return static_cast<int>(done.size());
  };
  int recorded = 0;
  for (const auto& e : fs::directory_iterator(committed / "runs")) recorded += e.is_directory();
  EXPECT_GE(recorded, 21);  // 21 when the format changed; more since
  EXPECT_EQ(ledger_format(committed.string()), kLedgerFormat);
  EXPECT_EQ(recorded_done(committed), recorded);

  // Format 1, as the ledger was before: both BC records with the eval key of before.
  const fs::path old = testkit::scratch_dir("ledger-v1") / "paper";
  fs::copy(committed, old, fs::copy_options::recursive);
  fs::remove(old / "ledger.json");
  std::map<std::string, std::string> before;
  for (const auto& e : fs::directory_iterator(old / "runs")) {
    if (e.path().filename().string().rfind("method=bc,", 0) != 0) continue;
    // The left turn's two draws were keyed alike before format 2; later BC records never were.
    if (read_json_file((e.path() / "config.json").string()).value("task", std::string()) !=
        "left_turn_aggressive")
      continue;
    for (const char* f : {"provenance.json", "eval.json", "checksums.json"})
      before[e.path().filename().string() + "/" + f] = read_text_file((e.path() / f).string());
    json prov = read_json_file((e.path() / "provenance.json").string());
    prov["stages"]["eval"]["key"] = "06cf570a52a34e8b";
    write_json_file((e.path() / "provenance.json").string(), prov);
    json eval = read_json_file((e.path() / "eval.json").string());
    eval["key"] = "06cf570a52a34e8b";
    write_json_file((e.path() / "eval.json").string(), eval, -1);
    write_checksums(e.path().string());
  }
  // Seeds 0 and 3 when the format changed, seed 1 since: three files each.
  const std::size_t bc_draws = before.size() / 3;
  ASSERT_GE(bc_draws, 2u);
  ASSERT_EQ(before.size(), 3 * bc_draws);
  EXPECT_EQ(ledger_format(old.string()), 1);
  try {
    recorded_done(old);
    ADD_FAILURE() << "a format-1 ledger was planned with";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("run `priorlab ledger migrate " + old.string() + "` first"),
              std::string::npos)
        << e.what();
  }
  LedgerMigration mig = ledger_migrate(old.string(), [&](const json& config) {
    return r.needs(ComponentKind::agent, config["train"]["agent"]).seeded;
  });
  EXPECT_EQ(mig.from, 1);
  EXPECT_EQ(mig.to, kLedgerFormat);
  EXPECT_EQ(mig.changed.size(), bc_draws);
  for (const auto& [file, text] : before)
    EXPECT_EQ(read_text_file((old / "runs" / file).string()), text) << file;
  EXPECT_EQ(recorded_done(old), recorded);
  // A second migration changes nothing.
  EXPECT_TRUE(ledger_migrate(old.string(), [](const json&) { return true; }).changed.empty());
}
