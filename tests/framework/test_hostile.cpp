// Manifests and ledgers are data (docs/security.md): every string field of a manifest
// and of a ledger record, set to payloads that a shell or gnuplot would run, goes through
// validate, plan, run, ledger add, report (tables, --plots, --site) and the Slurm backend's batch
// scripts, and is either refused with a one-line reason or inert. Every payload would create one
// sentinel file; it never exists. Nothing here goes through a shell either: the priorlab
// executable gets its arguments as a vector (run_process), or the test would run the payloads.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <unistd.h>

#include "core/json_util.h"
#include "execution/process.h"
#include "execution/runner.h"
#include "experiment/manifest.h"
#include "experiment/plan.h"
#include "host_fixture.h"
#include "records/checksums.h"
#include "reporting/plots.h"

using namespace priorlab;
namespace fs = std::filesystem;

namespace {

struct Result {
  int code;
  std::string output;  // stdout then stderr
};

Result priorlab(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {PRIORLAB_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  ProcessResult r = run_process(argv, {StderrTo::capture, ""});
  return {r.exit_code, r.out + r.err};
}

bool multi_line(const std::string& s) { return s.find_first_of("\n\r") != std::string::npos; }

// The payloads, each aimed at `sentinel` (an absolute path): what a shell, gnuplot or LaTeX would
// run, one kind of quoting or line break each.
std::vector<std::string> payloads_for(const std::string& sentinel) {
  const std::string& s = sentinel;
  return {
      "x`touch " + s + "`",                         // command substitution: a shell's, and gnuplot's in "..."
      "$(touch " + s + ")",                         // a shell's
      "$(touch${IFS}" + s + ")",                    // the same as one word (no blank)
      "a; touch " + s + "; b",                      // a second shell command
      "q' . system('touch " + s + "') . '",         // out of a single-quoted gnuplot string
      "q\" . system(\"touch " + s + "\") . \"",     // out of a double-quoted one
      "system(\"touch " + s + "\")",                // gnuplot's system() as the whole value
      "e\\\" `touch " + s + "` @m {x}_y^z & ~ \\",  // escapes, a macro, enhanced-text markup
      "\\input{/etc/hostname}\\write18{touch " + s + "}",  // LaTeX
      "n\ntouch " + s + "\n!touch " + s,                   // line breaks: a new shell or gnuplot command
      "c\r\x1b[2Ktouch " + s,                              // a carriage return and a terminal escape
  };
}

// No line of a command's output is a payload's second line: the payloads' line breaks never
// reach it, so none can fake a line of output (or become one of a script).
void expect_no_injected_line(const Result& r, const std::string& what) {
  EXPECT_EQ(r.output.find("\ntouch "), std::string::npos) << what << ":\n" << r.output;
  EXPECT_EQ(r.output.find("\n!touch "), std::string::npos) << what << ":\n" << r.output;
  EXPECT_EQ(r.output.find('\x1b'), std::string::npos) << what << ":\n" << r.output;
}

class Hostile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::canonical(testkit::scratch_dir("hostile"));
    sentinel_ = (dir_ / "SENTINEL").string();
    payloads_ = payloads_for(sentinel_);
    // Relative payloads ("touch SENTINEL" in a path) would land here too.
    previous_cwd_ = fs::current_path();
    fs::current_path(dir_);
  }
  void TearDown() override {
    fs::current_path(previous_cwd_);
    EXPECT_FALSE(fs::exists(sentinel_)) << "a payload ran";
  }
  void expect_nothing_ran(const std::string& after) {
    ASSERT_FALSE(fs::exists(sentinel_)) << "a payload ran: " << after;
  }
  json base_manifest() const {
    return {{"name", "hostile"},
            {"env", "pendulum"},
            {"train", {{"agent", "random"}, {"steps", 200}, {"checkpoint_every", 200}}},
            {"eval", {{"episodes", 1}}}};
  }
  std::string write_manifest(const std::string& name, const json& doc) const {
    std::string file = (dir_ / (name + ".json")).string();
    write_json_file(file, doc);
    return file;
  }
  fs::path dir_, previous_cwd_;
  std::string sentinel_;
  std::vector<std::string> payloads_;
};

// ---- The pieces: literals for gnuplot and the argument vector ----

TEST_F(Hostile, GnuplotLiteralsAreSingleQuotedData) {
  EXPECT_EQ(gp_path("/a/b'c"), "'/a/b''c'");
  EXPECT_EQ(gp_quote("it's"), "'it''s'");
  EXPECT_EQ(gp_quote("value_penalty"), "'value\\_penalty'");  // enhanced text: a literal underscore
  EXPECT_EQ(gp_quote("a^b{c}"), "'a\\^b\\{c\\}'");
  EXPECT_EQ(gp_quote("a&b"), "'a\\046b'");  // the SVG terminal writes an escaped & raw, its code as &amp;
  EXPECT_EQ(gp_quote("x`id`"), "'x`id`'");  // inside '...' gnuplot substitutes nothing
  EXPECT_EQ(gp_quote("one\ntwo\r"), "'one two '");  // one line: a newline would start a command
  EXPECT_THROW(gp_path("/tmp/a\nb"), UserError);    // a file name is exact or refused
  // gnuplot itself reads each literal back as exactly the string (where it is installed).
  if (find_program("gnuplot").empty()) GTEST_SKIP() << "no gnuplot";
  std::string script = "set print " + gp_path((dir_ / "printed.txt").string()) + "\n";
  std::string expected;
  for (const auto& p : payloads_) {
    if (multi_line(p)) continue;
    script += "print " + gp_path(p) + "\n";
    expected += p + "\n";
  }
  write_text_file((dir_ / "print.gp").string(), script);
  ProcessResult r = run_process({"gnuplot", (dir_ / "print.gp").string()}, {StderrTo::capture, ""});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.failure;
  EXPECT_EQ(read_text_file((dir_ / "printed.txt").string()), expected);
}

TEST_F(Hostile, ProgramsGetTheirArgumentsAsTheyAre) {
  for (const auto& p : payloads_) {
    ProcessResult r = run_process({"printf", "%s", p});
    ASSERT_EQ(r.exit_code, 0) << r.failure;
    EXPECT_EQ(r.out, p);
  }
  EXPECT_FALSE(find_program("sh").empty());
  EXPECT_EQ(find_program("sh")[0], '/');
  EXPECT_TRUE(find_program("no-such-program-priorlab").empty());
  ProcessResult missing = run_process({"no-such-program-priorlab"});
  EXPECT_EQ(missing.exit_code, -1);
  EXPECT_NE(missing.failure.find("not on PATH"), std::string::npos) << missing.failure;
  ProcessResult failing =
      run_process({"sh", "-c", "echo out; echo err >&2; exit 3"}, {StderrTo::capture, ""});
  EXPECT_EQ(failing.exit_code, 3);
  EXPECT_EQ(failing.out, "out\n");
  EXPECT_EQ(failing.err, "err\n");
  EXPECT_EQ(one_line("a\nb\x1b[2K", 200), "a b [2K");
}

// ---- Every manifest field, every payload: refused in one line, or accepted (and then inert) ----

TEST_F(Hostile, EveryManifestFieldRefusesInOneLineOrAccepts) {
  PluginRegistry registry;
  testkit::load_build_plugins(registry);
  auto one_line_only = [](const std::string& p) {
    return !multi_line(p) && p.find('\x1b') == std::string::npos;
  };
  auto one_word = [&](const std::string& p) { return one_line_only(p) && p.find(' ') == std::string::npos; };
  auto never = [](const std::string&) { return false; };
  auto always = [](const std::string&) { return true; };
  struct Field {
    std::string what;  // the JSON pointer a refusal names
    std::function<void(json&, const std::string&)> set;
    std::function<bool(const std::string&)> accepted;
  };
  auto at = [](const std::string& pointer) {
    return [pointer](json& doc, const std::string& p) { doc[json::json_pointer(pointer)] = p; };
  };
  std::vector<Field> fields = {
      {"/name", at("/name"), never},
      {"/method", at("/method"), one_line_only},
      {"/task", at("/task"), one_line_only},
      {"/description", at("/description"), always},
      {"/out_dir", at("/out_dir"), always},
      {"/ledger", at("/ledger"), always},
      {"/env", at("/env"), never},
      {"/train/agent", at("/train/agent"), never},
      {"/plugin_paths", [](json& d, const std::string& p) { d["plugin_paths"] = {p}; }, never},
      {"", at("/extends"), never},
      // Sweep labels: the overrides' values, in folder names, plan lines and problem notes.
      {"/method",
       [](json& d, const std::string& p) {
         d["sweep"] = {{"list", {{{"method", p}}}}};
       },
       one_line_only},
      {"",
       [](json& d, const std::string& p) {
         d["sweep"] = {{"list", {{{"description", p}}, {{"seed", 1}}}}};
       },
       always},
      {"/slurm/partition", at("/slurm/partition"), one_word},
      {"/slurm/time", at("/slurm/time"), one_word},
      {"/slurm/mem", at("/slurm/mem"), one_word},
      {"/slurm/account", at("/slurm/account"), one_word},
      {"/slurm/qos", at("/slurm/qos"), one_word},
      {"/slurm/gres", at("/slurm/gres"), one_word},
      {"/slurm/train/partition", at("/slurm/train/partition"), one_word},
      {"/slurm/extra/0", [](json& d, const std::string& p) { d["slurm"]["extra"] = {p}; }, never},
      {"/slurm/extra/0", [](json& d, const std::string& p) { d["slurm"]["extra"] = {"--comment=" + p}; },
       one_line_only},
  };
  for (const auto& field : fields)
    for (const auto& p : payloads_) {
      json doc = base_manifest();
      field.set(doc, p);
      std::vector<ManifestProblem> problems;
      Manifest m = load_manifest(write_manifest("m", doc), {}, registry, &problems);
      const std::string context = "field " + field.what + " = " + json(p).dump();
      if (field.accepted(p)) {
        EXPECT_TRUE(problems.empty()) << context << ": " << problems.front().line();
        continue;
      }
      ASSERT_FALSE(problems.empty()) << context << " was accepted";
      bool named = field.what.empty();
      for (const auto& problem : problems) {
        EXPECT_FALSE(multi_line(problem.line())) << context << ": " << problem.line();
        EXPECT_EQ(problem.line().find('\x1b'), std::string::npos) << context;
        named |= problem.pointer.rfind(field.what, 0) == 0;
      }
      EXPECT_TRUE(named) << context << ": " << problems.front().line();
      expect_nothing_ran(context);
    }
}

// ---- The command line end to end: a sweep of payloads, its ledger, a ledger of payloads ----

TEST_F(Hostile, ValidatePlanRunLedgerAndReportRunNothing) {
  json doc = base_manifest();
  // One run per payload: its method, task and description; a line break only where the schema
  // lets one through (description). The output folder's name is hostile too.
  // Runs differing in labels only share their train stage: those with a line break get seeds of
  // their own, so that their labels name stages in the runner's output too.
  json list = json::array();
  int seed = 0;
  for (const auto& p : payloads_)
    list.push_back(multi_line(p) || p.find('\x1b') != std::string::npos
                       ? json{{"description", p}, {"seed", ++seed}}
                       : json{{"method", p}, {"task", p}, {"description", p}});
  doc["sweep"] = {{"list", list}};
  const fs::path out =
      dir_ / "out '`touch SENTINEL`' $(touch SENTINEL); \"system('touch SENTINEL')\"\ntouch SENTINEL";
  doc["out_dir"] = out.string();
  const std::string m = write_manifest("sweep", doc);

  Result r = priorlab({"validate", m});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("valid (" + std::to_string(payloads_.size()) + " runs)"), std::string::npos)
      << r.output;
  r = priorlab({"plan", m});
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_injected_line(r, "plan");
  // A hostile ledger path, which plan consults: refused in one line or inert.
  for (const auto& p : {payloads_[4], payloads_[9]}) {
    json ledgered = base_manifest();
    ledgered["ledger"] = p;
    Result l =
        priorlab({"plan", write_manifest("ledgered", ledgered), "--out", (dir_ / "plan_out").string()});
    EXPECT_TRUE(l.code == 0 || l.code == 2) << l.output;
    expect_no_injected_line(l, "plan with the ledger " + json(p).dump());
  }
  expect_nothing_ran("plan");
  r = priorlab({"run", m, "--jobs", "2", "--ledger", "none"});
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_injected_line(r, "run");
  expect_nothing_ran("run");

  const fs::path ledger = dir_ / "ledger";
  r = priorlab({"ledger", "add", out.string(), ledger.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_injected_line(r, "ledger add");

  // The manifest's strings in the report of the output folder: tables, curves.
  const fs::path plots = dir_ / "plots '`touch SENTINEL`' $(touch SENTINEL) \"system('touch SENTINEL')\"";
  r = priorlab({"report", out.string(), "--format", "latex", "--plots", plots.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_injected_line(r, "report --format latex");
  EXPECT_EQ(r.output.find("\\input{"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("\\write18{"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(plots / "curves_pendulum.png"));  // the runs without a task of their own
  expect_nothing_ran("report of the output folder");

  // Someone's ledger: a record copied once per payload, its method and task (config.json and the
  // ledger's plan) rewritten to the payload, line breaks included, with checksums to match, as
  // the ledger's author could.
  const fs::path shared = dir_ / "shared";
  fs::copy(ledger, shared, fs::copy_options::recursive);
  const fs::path plan_file = fs::directory_iterator(shared / "plans")->path();
  json plan = read_json_file(plan_file.string());
  ASSERT_FALSE(plan["runs"].empty());
  const json entry = plan["runs"][0];
  const fs::path record = shared / entry["dir"].get<std::string>();
  plan["runs"] = json::array();
  for (std::size_t i = 0; i < payloads_.size(); ++i) {
    const std::string& p = payloads_[i];
    const fs::path copy = shared / "runs" / ("hostile-" + std::to_string(i));
    fs::copy(record, copy, fs::copy_options::recursive);
    json config = read_json_file((copy / "config.json").string());
    config["method"] = p;
    config["task"] = p;
    write_json_file((copy / "config.json").string(), config);
    fs::remove(copy / kChecksumsFile);
    write_checksums(copy.string());
    json e = entry;
    e["dir"] = "runs/hostile-" + std::to_string(i);
    e["method"] = p;
    e["task"] = p;
    e["label"] = "method=" + p;
    plan["runs"].push_back(e);
  }
  write_json_file(plan_file.string(), plan);
  for (const char* format : {"markdown", "latex", "csv"}) {
    r = priorlab({"report", shared.string(), "--format", format});
    ASSERT_EQ(r.code, 0) << format << ": " << r.output;
    expect_no_injected_line(r, std::string("report of a ledger, ") + format);
  }
  r = priorlab({"report", shared.string(), "--plots", (dir_ / "shared_plots").string(), "--site",
                (dir_ / "site").string()});
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_injected_line(r, "report --plots --site of a ledger");
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "shared_plots")) pngs += e.path().extension() == ".png";
  EXPECT_GE(pngs, 3) << "curves of the payload-named tasks";
  EXPECT_TRUE(fs::exists(dir_ / "site" / "README.md"));
  expect_nothing_ran("report of a ledger");
}

// ---- Slurm: values reach #SBATCH lines only, or are refused; a job id is a job id ----

class HostileSlurm : public Hostile {
 protected:
  void SetUp() override {
    Hostile::SetUp();
    // A stand-in sbatch that keeps each script it is given and prints what job_id holds; squeue
    // that knows no job.
    fs::create_directories(dir_ / "scripts");
    write_text_file((dir_ / "job_id").string(), "4242\n");
    const std::string sbatch = (dir_ / "sbatch").string();
    write_text_file(sbatch,
                    "#!/bin/sh\nfor last in \"$@\"; do :; done\n"
                    "n=$(ls '" +
                        (dir_ / "scripts").string() +
                        "' | wc -l)\n"
                        "cp \"$last\" '" +
                        (dir_ / "scripts").string() +
                        "'/$n.sbatch\n"
                        "cat '" +
                        (dir_ / "job_id").string() + "'\n");
    fs::permissions(sbatch, fs::perms::owner_all);
    ::setenv("PRIORLAB_SBATCH", sbatch.c_str(), 1);
    ::setenv("PRIORLAB_SQUEUE", "true", 1);
    testkit::load_build_plugins(registry_);
  }
  void TearDown() override {
    ::unsetenv("PRIORLAB_SBATCH");
    ::unsetenv("PRIORLAB_SQUEUE");
    Hostile::TearDown();
  }
  Manifest load(const json& doc) {
    std::vector<ManifestProblem> problems;
    Manifest m = load_manifest(write_manifest("slurm", doc), {}, registry_, &problems);
    for (const auto& p : problems) ADD_FAILURE() << p.line();
    return m;
  }
  RunOptions slurm_options() const {
    RunOptions o;
    o.backend = "slurm";
    o.executable = PRIORLAB_EXE;
    o.quiet = true;
    return o;
  }
  std::vector<fs::path> scripts() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir_ / "scripts")) out.push_back(e.path());
    return out;
  }
  PluginRegistry registry_;
};

TEST_F(HostileSlurm, WhatTheSchemaLetsThroughStaysOnSbatchLines) {
  json doc = base_manifest();
  json extra = json::array();
  for (const auto& p : payloads_)
    if (!multi_line(p) && p.find('\x1b') == std::string::npos) extra.push_back("--comment=" + p);
  doc["slurm"] = {{"partition", payloads_[2]}, {"extra", extra}, {"train", {{"qos", payloads_[2]}}}};
  doc["method"] = payloads_[4];
  doc["description"] = payloads_[9];
  Manifest m = load(doc);
  ASSERT_EQ(m.runs.size(), 1u);
  Plan plan = make_plan(m, (dir_ / "out").string());
  RunOptions o = slurm_options();
  o.sbatch_args = {"--comment=" + payloads_[0]};
  ASSERT_EQ(submit_slurm(plan, m, o), 0);
  const auto submitted = scripts();
  ASSERT_EQ(submitted.size(), 2u) << "train and eval";
  for (const auto& script : submitted) {
    std::istringstream lines(read_text_file(script.string()));
    int sbatch_lines = 0;
    for (std::string line; std::getline(lines, line);) {
      // A payload is on an #SBATCH line (a comment to bash, read by sbatch as options) or nowhere.
      if (line.find(sentinel_) != std::string::npos) {
        EXPECT_EQ(line.rfind("#SBATCH ", 0), 0u) << script << ": " << line;
      }
      sbatch_lines += line.rfind("#SBATCH --comment=", 0) == 0;
    }
    EXPECT_EQ(sbatch_lines, static_cast<int>(extra.size()) + 1) << script;
    ProcessResult syntax = run_process({"bash", "-n", script.string()}, {StderrTo::capture, ""});
    EXPECT_EQ(syntax.exit_code, 0) << script << ": " << syntax.err;
  }
  const json jobs = read_json_file((dir_ / "out" / "slurm" / "jobs.json").string());
  for (auto it = jobs.begin(); it != jobs.end(); ++it) EXPECT_EQ(it.value()["job"], "4242");
  expect_nothing_ran("submission");
}

TEST_F(HostileSlurm, TheHostRefusesWhatTheSchemaWouldHaveInOneLine) {
  // Values that reach the script without the schema (an older host's manifest, a bug): each
  // refused before any script is written, naming its pointer.
  const Manifest clean = load(base_manifest());
  ASSERT_EQ(clean.runs.size(), 1u);
  const std::vector<std::string> keys = {"partition", "time", "mem", "account", "qos", "gres"};
  for (const auto& p : payloads_) {
    const bool word = !multi_line(p) && p.find_first_of(" \x1b") == std::string::npos;
    std::vector<std::pair<std::string, json>> cases;  // pointer, slurm block
    for (const auto& k : keys) cases.push_back({"/slurm/" + k, json{{k, p}}});
    cases.push_back({"/slurm/train/partition", json{{"train", {{"partition", p}}}}});
    cases.push_back({"/slurm/extra/0", json{{"extra", {p}}}});
    cases.push_back({"/slurm/extra/1", json{{"extra", {"--ok", "--comment=" + p}}}});
    for (const auto& [pointer, block] : cases) {
      const bool fine = pointer == "/slurm/extra/1"   ? !multi_line(p) && p.find('\x1b') == std::string::npos
                        : pointer == "/slurm/extra/0" ? false
                                                      : word;
      if (fine) continue;
      Manifest m = clean;
      m.runs[0].config["slurm"] = block;
      Plan plan = make_plan(m, (dir_ / "refused").string());
      try {
        submit_slurm(plan, m, slurm_options());
        ADD_FAILURE() << pointer << " = " << json(p).dump() << " was submitted";
      } catch (const UserError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(":" + pointer + ": "), std::string::npos) << what;
        EXPECT_FALSE(multi_line(what)) << what;
      }
    }
  }
  EXPECT_TRUE(scripts().empty());
  EXPECT_FALSE(fs::exists(dir_ / "refused" / "slurm")) << "refused before anything is written";
  // An output folder whose path would break an #SBATCH line.
  Manifest m = clean;
  Plan plan = make_plan(m, (dir_ / "o\ntouch SENTINEL").string());
  EXPECT_THROW(submit_slurm(plan, m, slurm_options()), UserError);
  RunOptions o = slurm_options();
  o.sbatch_args = {"--comment=x\ntouch " + sentinel_};
  plan = make_plan(m, (dir_ / "refused").string());
  EXPECT_THROW(submit_slurm(plan, m, o), UserError);
  expect_nothing_ran("refusals");
}

TEST_F(HostileSlurm, AJobIdIsWhatSbatchParsablePrintsOrTheSubmissionFails) {
  const std::string m = write_manifest("ids", base_manifest());
  // A wrapper's sentence, a line break, a sentence before the id: no job id.
  const std::vector<std::string> not_ids = {"Submitted batch job 17", "17\ntouch " + sentinel_, "x 17", ""};
  for (const auto& printed : not_ids) {
    write_text_file((dir_ / "job_id").string(), printed + "\n");
    const fs::path out = dir_ / ("out" + std::to_string(printed.size()));
    Result r = priorlab({"run", m, "--backend", "slurm", "--out", out.string()});
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("printed no job id"), std::string::npos) << r.output;
    expect_no_injected_line(r, "sbatch printing " + json(printed).dump());
    if (!printed.empty()) {
      EXPECT_NE(r.output.find("'" + one_line(printed) + "'"), std::string::npos) << r.output;
    }
    const json jobs = read_json_file((out / "slurm" / "jobs.json").string());
    EXPECT_TRUE(jobs.empty()) << jobs.dump();
  }
  // sbatch --parsable's own forms: the id, or the id and the cluster.
  write_text_file((dir_ / "job_id").string(), "17;cluster-a\n");
  Result r = priorlab({"run", m, "--backend", "slurm", "--out", (dir_ / "good").string()});
  ASSERT_EQ(r.code, 0) << r.output;
  const json jobs = read_json_file((dir_ / "good" / "slurm" / "jobs.json").string());
  ASSERT_FALSE(jobs.empty());
  for (auto it = jobs.begin(); it != jobs.end(); ++it) EXPECT_EQ(it.value()["job"], "17");
  expect_nothing_ran("job ids");
}

}  // namespace
