// priorlab: the host program. Subcommands follow docs/architecture.md's command-line contract.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <malloc.h>
#include <unistd.h>

#include "bench.h"
#include "priorlab/demo_file.h"
#include "demos.h"
#include "docs.h"
#include "ledger.h"
#include "manifest.h"
#include "plan.h"
#include "plugin_registry.h"
#include "priorlab/demonstrator.h"
#include "render.h"
#include "report_site.h"
#include "report.h"
#include "runner.h"
#include "stage.h"

namespace fs = std::filesystem;
using namespace priorlab;

namespace {

std::string self_executable(const char* argv0) {
  std::error_code ec;
  auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::absolute(argv0).string() : p.string();
}

void load_plugins(PluginRegistry& registry, const std::vector<std::string>& extra, bool print_errors) {
  std::vector<std::string> paths = PluginRegistry::default_search_paths();
  paths.insert(paths.end(), extra.begin(), extra.end());
  registry.load_directories(paths);
  if (print_errors)
    for (const auto& e : registry.errors()) std::fprintf(stderr, "priorlab: plugin error: %s\n", e.c_str());
}

// Loads and checks a manifest; prints each problem as FILE:/pointer: reason.
bool load_checked(const std::string& file, const std::vector<std::string>& sets, PluginRegistry& registry,
                  Manifest* manifest) {
  std::vector<ManifestProblem> problems;
  *manifest = load_manifest(file, sets, registry, &problems);
  for (const auto& p : problems) std::fprintf(stderr, "%s\n", p.line().c_str());
  return problems.empty();
}

json parse_json_option(const std::string& text, const std::string& option) {
  if (text.empty()) return json::object();
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw UserError(option + ": not valid JSON: " + text);
  }
}

json block_from(const std::string& name, const std::string& config_text, const std::string& option) {
  json block = parse_json_option(config_text, option);
  if (!block.is_object()) throw UserError(option + ": expected a JSON object");
  block["name"] = name;
  return block;
}

}  // namespace

int main(int argc, char** argv) {
  // Keep large blocks (a batch of 32 bird's-eye stacks is 7 MB of floats) on the heap instead of
  // mmap/munmap per allocation: glibc's default returns them to the kernel after each update and
  // pays page faults on the next, which doubled the update time (docs/agents.md).
  ::mallopt(M_MMAP_THRESHOLD, 256 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{"priorlab: deep RL with imitative expert priors for autonomous driving.\n"
               "Runs JSON experiment manifests through plugins (environments, demonstrators, priors,\n"
               "regularisers, agents). See docs/ for the manifest reference and run-folder format."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("priorlab ") + PRIORLAB_VERSION);
  std::vector<std::string> plugin_paths;
  app.add_option("--plugin-path", plugin_paths, "Extra plugin folder (repeatable); PRIORLAB_PLUGIN_PATH too");

  // plugins
  auto* plugins = app.add_subcommand("plugins", "List every loaded component: kind, name, library, version");
  bool plugins_json = false, plugins_schema = false;
  plugins->add_flag("--json", plugins_json, "JSON output (with each component's config schema)");
  plugins->add_flag("--schemas", plugins_schema, "Print each component's config schema");

  // validate
  auto* validate = app.add_subcommand("validate", "Check a manifest: exit 0 when valid, 2 with FILE:/pointer: reason lines when not");
  std::string manifest_file;
  std::vector<std::string> sets;
  validate->add_option("manifest", manifest_file, "Manifest file")->required();
  validate->add_option("--set", sets, "Override a dotted path, e.g. --set train.steps=2000 (repeatable)");

  // plan
  auto* plan_cmd = app.add_subcommand("plan", "Show the expanded runs and stages, and what is cached; runs nothing");
  std::string out_dir;
  bool plan_json = false;
  plan_cmd->add_option("manifest", manifest_file, "Manifest file")->required();
  plan_cmd->add_option("--set", sets, "Override a dotted path (repeatable)");
  std::string ledger_dir;
  plan_cmd->add_option("--out", out_dir, "Output folder (default: the manifest's out_dir, else runs/<manifest name>)");
  plan_cmd->add_option("--ledger", ledger_dir, "Results ledger to consult (default: the manifest's ledger; none: no ledger)");
  plan_cmd->add_flag("--json", plan_json, "JSON output");

  // run
  auto* run_cmd = app.add_subcommand("run", "Execute a manifest; rerunning skips finished stages and resumes interrupted ones");
  RunOptions run_options;
  run_cmd->add_option("manifest", manifest_file, "Manifest file")->required();
  run_cmd->add_option("--set", sets, "Override a dotted path (repeatable)");
  run_cmd->add_option("--out", out_dir, "Output folder (default: the manifest's out_dir, else runs/<manifest name>)");
  run_cmd->add_option("--ledger", ledger_dir, "Results ledger: runs recorded there are not rerun (default: the manifest's ledger; none: no ledger)");
  run_cmd->add_option("--jobs,-j", run_options.jobs, "Stages run in parallel (local backend)")->check(CLI::PositiveNumber);
  run_cmd->add_option("--backend", run_options.backend, "local or slurm")->check(CLI::IsMember({"local", "slurm"}));
  run_cmd->add_option("--cores", run_options.cores, "Cores shared by the jobs (default: this machine's)");
  run_cmd->add_flag("--quiet,-q", run_options.quiet, "No progress output");

  // ledger
  auto* ledger_cmd = app.add_subcommand("ledger", "The results ledger: compact records of finished runs, kept in git");
  ledger_cmd->require_subcommand(1);
  auto* ledger_add_cmd = ledger_cmd->add_subcommand(
      "add", "Record every finished run of an output folder (config, provenance, metrics, updates, eval, best.json; "
             "content hashes of the demonstrations and priors they read) into a ledger folder");
  std::string ledger_out;
  bool ledger_policy = false;
  ledger_add_cmd->add_option("out", ledger_out, "Output folder of priorlab run")->required();
  ledger_add_cmd->add_option("ledger", ledger_dir, "Ledger folder, e.g. results/paper")->required();
  ledger_add_cmd->add_flag("--with-policy", ledger_policy, "Keep the tested policy's weights too (best/agent, else the final one)");

  // report
  auto* report_cmd = app.add_subcommand("report", "Results tables (and training curves) from run folders, with the paper's numbers beside ours");
  std::vector<std::string> report_dirs;
  std::string report_format = "markdown", plots_dir, paper_file, report_output;
  double smooth_steps = 3000;
  report_cmd->add_option("dirs", report_dirs, "Run folders or folders holding them")->required();
  report_cmd->add_option("--format", report_format, "markdown, latex, csv or json")
      ->check(CLI::IsMember({"markdown", "latex", "csv", "json"}));
  report_cmd->add_option("--plots", plots_dir, "Write training curves per task (PNG and SVG) into this folder: curves_TASK, and from updates.csv kl_TASK (KL to the prior) and multiplier_TASK (lambda or temperature)");
  report_cmd->add_option("--smooth-steps", smooth_steps, "EMA span of the curves in environment steps");
  std::string curve = "success";
  report_cmd->add_option("--curve", curve, "success (rolling success rate) or return")->check(CLI::IsMember({"success", "return"}));
  report_cmd->add_option("--paper", paper_file, "paper_results.json (default: the shared reference copy)");
  std::string site_dir;
  report_cmd->add_option("--site", site_dir,
                         "Write the results site into this folder (docs/results): README.md with Tables 2-5 in the "
                         "paper's layout, Figs. 4-7, sample efficiency against SAC, probability of improvement, IQM, "
                         "diagnostics, and results.json");
  report_cmd->add_option("--output,-o", report_output, "Write the table to this file instead of stdout");

  // bench
  auto* bench = app.add_subcommand("bench", "Throughput figures");
  bench->require_subcommand(1);
  auto* bench_env_cmd = bench->add_subcommand("env", "Environment steps per second with random actions, observations built");
  std::string env_name, env_config, agent_name, agent_config, regulariser, prior_name;
  long bench_steps = 20000, max_warmup = 100000;
  int bench_updates = 20, bench_threads = 1;
  std::uint64_t bench_seed = 0;
  bool bench_json = false;
  bench_env_cmd->add_option("--env", env_name, "Environment name")->required();
  bench_env_cmd->add_option("--config", env_config, "Environment config as JSON");
  bench_env_cmd->add_option("--steps", bench_steps, "Steps to time")->check(CLI::PositiveNumber);
  bench_env_cmd->add_option("--seed", bench_seed, "Seed");
  bench_env_cmd->add_flag("--json", bench_json, "JSON output");
  auto* bench_update_cmd = bench->add_subcommand("update", "Milliseconds per gradient update of an agent");
  bench_update_cmd->add_option("--agent", agent_name, "Agent name")->required();
  bench_update_cmd->add_option("--agent-config", agent_config, "Agent config as JSON");
  bench_update_cmd->add_option("--regulariser", regulariser, "Regulariser name (sets the agent's regulariser)");
  bench_update_cmd->add_option("--prior", prior_name, "Prior name (an untrained prior of this kind is given to the agent)");
  bench_update_cmd->add_option("--env", env_name, "Environment whose observations fill the agent (default left_turn, else pendulum)");
  bench_update_cmd->add_option("--config", env_config, "Environment config as JSON");
  bench_update_cmd->add_option("--updates", bench_updates, "Updates to time")->check(CLI::PositiveNumber);
  bench_update_cmd->add_option("--threads", bench_threads, "Torch threads")->check(CLI::PositiveNumber);
  bench_update_cmd->add_option("--max-warmup", max_warmup, "Give up when no update came after this many transitions");
  bench_update_cmd->add_option("--seed", bench_seed, "Seed");
  std::string bench_encoder;
  bench_update_cmd->add_option("--encoder", bench_encoder,
                               "Image encoder on the CPU: onednn (default) or torch (sets PRIORLAB_ENCODER_BACKEND)")
      ->check(CLI::IsMember({"onednn", "torch"}));
  bench_update_cmd->add_flag("--json", bench_json, "JSON output");

  // env
  auto* env_cmd = app.add_subcommand("env", "Environment tools");
  env_cmd->require_subcommand(1);
  auto* render_cmd = env_cmd->add_subcommand("render", "Write PNG frames (and an MP4) of an episode: bird's-eye view beside a wider top view");
  RenderOptions render;
  render_cmd->add_option("--env", render.env, "Environment name")->required();
  render_cmd->add_option("--config", env_config, "Environment config as JSON");
  render_cmd->add_option("--policy", render.policy, "random, zero, constant:A0,A1, demonstrator:NAME or agent:RUN_DIR");
  render_cmd->add_option("--policy-config", render.policy_config, "Demonstrator config as JSON");
  render_cmd->add_option("--out", render.out_dir, "Output folder")->required();
  render_cmd->add_option("--steps", render.max_steps, "At most this many steps");
  render_cmd->add_option("--every", render.every, "Write every Nth frame");
  render_cmd->add_option("--seed", render.seed, "Episode seed");
  render_cmd->add_option("--flow", render.flow, "Flow index (default: from the seed)");
  render_cmd->add_option("--split", render.split, "train or test")->check(CLI::IsMember({"train", "test"}));
  render_cmd->add_flag("--video", render.video, "Also write episode.mp4");

  // demos
  auto* demos_cmd = app.add_subcommand("demos", "Demonstration files");
  demos_cmd->require_subcommand(1);
  auto* inspect_cmd = demos_cmd->add_subcommand("inspect", "Counts, lengths and action histograms of a demonstration file");
  std::string demo_file;
  bool inspect_json = false;
  inspect_cmd->add_option("file", demo_file, "HDF5 file")->required();
  inspect_cmd->add_flag("--json", inspect_json, "JSON output");

  auto* collect_cmd = demos_cmd->add_subcommand("collect", "Drive a demonstrator and keep its successful episodes in an HDF5 file (resumes a partial file)");
  std::string demonstrator_name, demonstrator_config, demos_split = "train";
  CollectOptions collect;
  collect_cmd->add_option("--env", env_name, "Environment name")->required();
  collect_cmd->add_option("--config", env_config, "Environment config as JSON");
  collect_cmd->add_option("--demonstrator", demonstrator_name, "Demonstrator name")->required();
  collect_cmd->add_option("--demonstrator-config", demonstrator_config, "Demonstrator config as JSON");
  collect_cmd->add_option("--count", collect.count, "Successful episodes to keep")->check(CLI::PositiveNumber);
  collect_cmd->add_option("--max-attempts", collect.max_attempts, "Give up after this many episodes")->check(CLI::PositiveNumber);
  collect_cmd->add_option("--seed", collect.seed, "Seed of the episodes");
  collect_cmd->add_option("--split", demos_split, "train or test flows")->check(CLI::IsMember({"train", "test"}));
  collect_cmd->add_option("--out", demo_file, "HDF5 file to write")->required();
  collect_cmd->add_flag("--keep-all", collect.keep_all, "Keep every finished episode, not only successful ones");
  auto* evaluate_cmd = demos_cmd->add_subcommand("evaluate", "Success rate and duration of a demonstrator on every flow of a split");
  int evaluate_episodes = 0;
  bool evaluate_json = false;
  evaluate_cmd->add_option("--env", env_name, "Environment name")->required();
  evaluate_cmd->add_option("--config", env_config, "Environment config as JSON");
  evaluate_cmd->add_option("--demonstrator", demonstrator_name, "Demonstrator name")->required();
  evaluate_cmd->add_option("--demonstrator-config", demonstrator_config, "Demonstrator config as JSON");
  evaluate_cmd->add_option("--split", demos_split, "train or test flows")->check(CLI::IsMember({"train", "test"}));
  evaluate_cmd->add_option("--episodes", evaluate_episodes, "Episodes (default: one per flow of the split)");
  evaluate_cmd->add_option("--seed", collect.seed, "Seed of the episodes");
  evaluate_cmd->add_flag("--json", evaluate_json, "JSON output with every episode");

  // docs
  auto* docs_cmd = app.add_subcommand("docs", "Print reference documentation generated from the schemas");
  docs_cmd->require_subcommand(1);
  auto* docs_manifest = docs_cmd->add_subcommand("manifest", "The manifest reference (markdown)");
  auto* docs_components = docs_cmd->add_subcommand("components", "Every loaded component's parameters (markdown)");

  // internal: one stage in this process
  auto* stage_cmd = app.add_subcommand("_stage", "");
  stage_cmd->group("");  // hidden: the runner's
  std::string spec_file;
  stage_cmd->add_option("--spec", spec_file)->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    if (*stage_cmd) return run_stage_file(spec_file);

    PluginRegistry registry;
    if (*plugins) {
      load_plugins(registry, plugin_paths, !plugins_json);
      if (plugins_json) {
        json out = {{"components", json::array()}, {"errors", registry.errors()}, {"abi_version", kAbiVersion}};
        for (const auto* c : registry.components())
          out["components"].push_back({{"kind", to_string(c->kind)}, {"name", c->name}, {"library", c->library},
                                       {"version", c->library_version}, {"file", c->file},
                                       {"description", c->description}, {"config_schema", c->schema.document()}});
        std::cout << out.dump(2) << "\n";
      } else {
        std::printf("%-13s %-20s %-16s %-8s %s\n", "KIND", "NAME", "LIBRARY", "VERSION", "DESCRIPTION");
        for (const auto* c : registry.components()) {
          std::printf("%-13s %-20s %-16s %-8s %s\n", to_string(c->kind), c->name.c_str(), c->library.c_str(),
                      c->library_version.c_str(), c->description.c_str());
          if (plugins_schema) std::printf("%s\n", c->schema.document().dump(2).c_str());
        }
      }
      return 0;
    }
    if (*validate) {
      load_plugins(registry, plugin_paths, true);
      Manifest m;
      if (!load_checked(manifest_file, sets, registry, &m)) return 2;
      std::printf("%s: valid (%zu run%s)\n", manifest_file.c_str(), m.runs.size(), m.runs.size() == 1 ? "" : "s");
      return 0;
    }
    if (*plan_cmd || *run_cmd) {
      load_plugins(registry, plugin_paths, true);
      Manifest m;
      if (!load_checked(manifest_file, sets, registry, &m)) return 2;
      Plan plan = make_plan(m, out_dir, ledger_dir);
      if (*plan_cmd) {
        if (plan_json) {
          std::cout << plan.to_json().dump(2) << "\n";
          return 0;
        }
        std::printf("%s: %zu run(s) in %s\n", manifest_file.c_str(), plan.runs.size(), plan.out_dir.c_str());
        if (!plan.ledger_dir.empty()) std::printf("ledger: %s\n", plan.ledger_dir.c_str());
        for (std::size_t r = 0; r < plan.runs.size(); ++r)
          std::printf("  run %zu %s [%s / %s, seed %d] -> %s\n", r,
                      plan.runs[r].label.empty() ? "(no sweep)" : plan.runs[r].label.c_str(),
                      plan.runs[r].config.value("method", "").c_str(), plan.runs[r].config.value("task", "").c_str(),
                      plan.runs[r].config.value("seed", 0), plan.run_dirs[r].c_str());
        std::printf("stages:\n");
        for (std::size_t i = 0; i < plan.stages.size(); ++i) {
          const Stage& s = plan.stages[i];
          std::string inputs;
          for (int in : s.inputs) inputs += (inputs.empty() ? "" : ",") + std::to_string(in);
          std::printf("  [%zu] %-5s %s %-7s used by %zu run(s)%s%s\n", i, to_string(s.kind), s.key.c_str(),
                      to_string(s.state), s.runs.size(), inputs.empty() ? "" : ", reads ",
                      inputs.c_str());
        }
        return 0;
      }
      run_options.executable = self_executable(argv[0]);
      return run_plan(plan, m, run_options);
    }
    if (*ledger_add_cmd) {
      LedgerAddResult r = ledger_add(ledger_out, ledger_dir, ledger_policy);
      for (const auto& name : r.added) std::printf("recorded %s\n", name.c_str());
      for (const auto& why : r.skipped) std::printf("not recorded %s\n", why.c_str());
      std::printf("%s: %zu run(s) recorded, %zu already there, %zu not finished; %d demos/prior record(s) added\n",
                  ledger_dir.c_str(), r.added.size(), r.already.size(), r.skipped.size(), r.stages);
      return 0;
    }
    if (*report_cmd) {
      auto runs = find_runs(report_dirs);
      // A results site may be drawn before any run is recorded (every cell "not run").
      if (runs.empty() && site_dir.empty()) throw UserError("no run folders under " + report_dirs.front());
      json report = build_report(runs, load_paper_results(paper_file));
      std::string text = render_report(report, report_format);
      if (report_output.empty()) {
        std::cout << text;
      } else {
        write_text_file(report_output, text);
      }
      if (!plots_dir.empty())
        for (const auto& f : write_plots(runs, plots_dir, smooth_steps, curve)) std::fprintf(stderr, "wrote %s\n", f.c_str());
      if (!site_dir.empty()) {
        SiteOptions site;
        site.dir = site_dir;
        site.smooth_steps = smooth_steps;
        site.command = "priorlab report";
        for (const auto& d : report_dirs) {
          site.command += " " + d;
          site.stage_record_dirs.push_back((std::filesystem::path(d) / "stages").string());
        }
        site.command += " --site " + site_dir;
        site.appendix = results_site_appendix();
        json written = write_results_site(runs, load_paper_results(paper_file), site);
        std::fprintf(stderr, "wrote %s/README.md, results.json and %zu figure(s)\n", site_dir.c_str(),
                     written["figures"].size());
      }
      return 0;
    }
    if (*bench_env_cmd) {
      load_plugins(registry, plugin_paths, true);
      json r = bench_env(registry, block_from(env_name, env_config, "--config"), bench_steps, bench_seed);
      if (bench_json) std::cout << r.dump() << "\n";
      else
        for (auto it = r.begin(); it != r.end(); ++it) std::cout << it.key() << ": " << it.value().dump() << "\n";
      return 0;
    }
    if (*bench_update_cmd) {
      if (!bench_encoder.empty()) ::setenv("PRIORLAB_ENCODER_BACKEND", bench_encoder.c_str(), 1);
      load_plugins(registry, plugin_paths, true);
      json agent = block_from(agent_name, agent_config, "--agent-config");
      if (!regulariser.empty()) agent["regulariser"] = regulariser;
      if (env_name.empty())
        env_name = registry.find(ComponentKind::environment, "left_turn") ? "left_turn" : "pendulum";
      json prior = prior_name.empty() ? json(nullptr) : json(prior_name);
      json r = bench_update(registry, block_from(env_name, env_config, "--config"), agent, prior, bench_updates,
                            bench_seed, bench_threads, max_warmup);
      if (bench_json) std::cout << r.dump() << "\n";
      else
        for (auto it = r.begin(); it != r.end(); ++it) std::cout << it.key() << ": " << it.value().dump() << "\n";
      return 0;
    }
    if (*render_cmd) {
      load_plugins(registry, plugin_paths, true);
      render.env_config = parse_json_option(env_config, "--config");
      int frames = render_episode(registry, render);
      std::fprintf(stderr, "wrote %d frame(s) to %s\n", frames, render.out_dir.c_str());
      return 0;
    }
    if (*docs_manifest) {
      std::cout << manifest_reference();
      return 0;
    }
    if (*docs_components) {
      load_plugins(registry, plugin_paths, true);
      std::cout << components_reference(registry);
      return 0;
    }
    if (*collect_cmd || *evaluate_cmd) {
      load_plugins(registry, plugin_paths, true);
      install_stop_handlers();
      StageLog log;
      Context ctx;
      ctx.seed = mix_seed(collect.seed, 21);
      ctx.log = &log;
      auto env = registry.create_as<Environment>(ComponentKind::environment, block_from(env_name, env_config, "--config"), ctx);
      auto demonstrator = registry.create_as<Demonstrator>(
          ComponentKind::demonstrator, block_from(demonstrator_name, demonstrator_config, "--demonstrator-config"), ctx);
      Split split = demos_split == "test" ? Split::test : Split::train;
      if (*collect_cmd) {
        collect.split = split;
        json r = collect_demonstrations(*env, *demonstrator, demonstrator_name, demo_file, collect, &log, nullptr);
        std::printf("%s: %d demonstration(s) kept of %ld attempt(s)\n", demo_file.c_str(), r["episodes"].get<int>(),
                    r["attempts"].get<long>());
        if (stop_level() > 0) return kStageInterrupted;
        return r["episodes"].get<int>() >= collect.count ? 0 : 1;
      }
      json r = evaluate_demonstrator(*env, *demonstrator, split, evaluate_episodes, collect.seed);
      if (evaluate_json) {
        std::cout << r.dump(2) << "\n";
      } else {
        const json& a = r["aggregate"];
        std::printf("%s on %s (%s flows): success %d/%d = %.1f%%, duration %s s, outcomes %s\n", demonstrator_name.c_str(),
                    env_name.c_str(), demos_split.c_str(), a["successes"].get<int>(), a["episodes"].get<int>(),
                    100.0 * a["success_rate"].get<double>(),
                    a["duration_mean_s"].is_null() ? "-" : (format_number(std::round(a["duration_mean_s"].get<double>() * 100) / 100) + " +- " +
                                                             format_number(std::round(a["duration_sd_s"].get<double>() * 100) / 100)).c_str(),
                    a["outcomes"].dump().c_str());
      }
      return 0;
    }
    if (*inspect_cmd) {
      json summary = inspect_demos(demo_file);
      if (inspect_json) std::cout << summary.dump(2) << "\n";
      else std::cout << format_demo_summary(summary);
      return 0;
    }
  } catch (const UserError& e) {
    std::fprintf(stderr, "priorlab: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "priorlab: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
