// priorlab plan: the expanded runs and stages, and what is cached or recorded; runs nothing.
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli.h"
#include "plan.h"

namespace priorlab::cli {

void add_plan_command(CLI::App& app, Host& host) {
  auto* cmd = app.add_subcommand("plan", "Show the expanded runs and stages, and what is cached; runs nothing");
  struct Options : ManifestOptions {
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  add_manifest_options(cmd, *o, "Results ledger to consult (default: the manifest's ledger; none: no ledger)");
  cmd->add_flag("--json", o->json, "JSON output");
  cmd->callback([o, &host] {
    Manifest m;
    Plan plan;
    if (!load_plan(host, *o, &m, &plan)) {
      host.exit_code = 2;
      return;
    }
    if (o->json) {
      std::cout << plan.to_json().dump(2) << "\n";
      return;
    }
    std::printf("%s: %zu run(s) in %s\n", o->manifest.c_str(), plan.runs.size(), plan.out_dir.c_str());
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
                  to_string(s.state), s.runs.size(), inputs.empty() ? "" : ", reads ", inputs.c_str());
    }
  });
}

}  // namespace priorlab::cli
