// priorlab run: a manifest executed; rerunning skips finished stages and resumes the others.
#include <memory>

#include "cli.h"
#include "plan.h"
#include "runner.h"

namespace priorlab::cli {

void add_run_command(CLI::App& app, Host& host) {
  auto* cmd = app.add_subcommand("run", "Execute a manifest; rerunning skips finished stages and resumes interrupted ones");
  struct Options : ManifestOptions {
    RunOptions run;
  };
  auto o = std::make_shared<Options>();
  add_manifest_options(cmd, *o, "Results ledger: runs recorded there are not rerun (default: the manifest's ledger; none: no ledger)");
  cmd->add_option("--jobs,-j", o->run.jobs, "Stages run in parallel (local backend)")->check(CLI::PositiveNumber);
  cmd->add_option("--backend", o->run.backend, "local or slurm")->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_option("--cores", o->run.cores, "Cores shared by the jobs (default: this machine's)");
  cmd->add_flag("--quiet,-q", o->run.quiet, "No progress output");
  cmd->callback([o, &host] {
    Manifest m;
    Plan plan;
    if (!load_plan(host, *o, &m, &plan)) {
      host.exit_code = 2;
      return;
    }
    o->run.executable = host.executable;
    host.exit_code = run_plan(plan, m, o->run);
  });
}

}  // namespace priorlab::cli
