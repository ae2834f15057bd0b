// priorlab run: a manifest executed; rerunning skips finished stages and resumes the others.
#include <iostream>
#include <memory>

#include "cli/cli.h"
#include "execution/runner.h"
#include "experiment/plan.h"
#include "search/search.h"

namespace priorlab::cli {

void add_run_command(CLI::App& app, Host& host) {
  auto* cmd = app.add_subcommand(
      "run", "Execute a manifest; rerunning skips finished stages and resumes interrupted ones");
  struct Options : ManifestOptions {
    RunOptions run;
  };
  auto o = std::make_shared<Options>();
  add_manifest_options(
      cmd, *o,
      "Results ledger: runs recorded there are not rerun (default: the manifest's ledger; none: no ledger)");
  cmd->add_option(
         "--jobs,-j", o->run.jobs,
         "Stages run in parallel (local backend; default: one one-thread job per core for a sweep of "
         "several runs, one job for a single run)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--backend", o->run.backend, "local or slurm")->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_option("--cores", o->run.cores, "Cores shared by the jobs (default: this machine's)");
  cmd->add_flag("--quiet,-q", o->run.quiet, "No progress output");
  cmd->add_option(
      "--sbatch", o->run.sbatch_args,
      "Slurm: an extra sbatch option for every job, e.g. --sbatch=--constraint=avx512 (repeatable; after "
      "the manifest's slurm block, see docs/slurm.md)");
  cmd->callback([o, &host] {
    Manifest m;
    Plan plan;
    if (!load_plan(host, *o, &m, &plan)) {
      host.exit_code = 2;
      return;
    }
    o->run.executable = host.executable;
    if (m.document.contains("sweep") && m.document["sweep"].contains("search")) {
      // Trials asked of Optuna, each loaded as this manifest with its settings as the sweep's list.
      auto load = [&](const std::vector<std::string>& extra, Manifest* trial) {
        std::vector<std::string> sets = o->sets;
        sets.insert(sets.end(), extra.begin(), extra.end());
        return load_checked(o->manifest, sets, host.plugins(), trial);
      };
      host.exit_code = run_search(m, load, o->out_dir, o->ledger_dir, o->run);
      return;
    }
    host.exit_code = run_plan(plan, m, o->run);
  });
}

void add_status_command(CLI::App& app, Host&) {
  auto* cmd = app.add_subcommand(
      "status",
      "Each run's stages in an output folder: done, running, queued (Slurm), failed with the reason");
  struct Options {
    std::string out;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("out", o->out, "Output folder of priorlab run")->required();
  cmd->add_flag("--json", o->json, "JSON output");
  cmd->callback([o] {
    json status = run_status(o->out);
    if (o->json)
      std::cout << status.dump(2) << "\n";
    else
      std::cout << format_status(status);
  });
}

}  // namespace priorlab::cli
