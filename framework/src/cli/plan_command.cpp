// priorlab plan: the expanded runs and stages, and what is cached or recorded; runs nothing.
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/cli.h"
#include "execution/process.h"
#include "experiment/plan.h"
#include "search/search.h"

namespace priorlab::cli {

void add_plan_command(CLI::App& app, Host& host) {
  auto* cmd =
      app.add_subcommand("plan", "Show the expanded runs and stages, and what is cached; runs nothing");
  struct Options : ManifestOptions {
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  add_manifest_options(cmd, *o,
                       "Results ledger to consult (default: the manifest's ledger; none: no ledger)");
  cmd->add_flag("--json", o->json, "JSON output");
  cmd->callback([o, &host] {
    Manifest m;
    Plan plan;
    if (!load_plan(host, *o, &m, &plan)) {
      host.exit_code = 2;
      return;
    }
    if (o->json) {
      json doc = plan.to_json();
      const auto libraries = manifest_plugin_libraries(m);
      if (!libraries.empty()) doc["plugin_libraries"] = libraries;  // code, not data: docs/security.md
      std::cout << doc.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
      return;
    }
    std::printf("%s: %zu run(s) in %s\n", o->manifest.c_str(), plan.runs.size(),
                one_line(plan.out_dir, 4096).c_str());
    print_manifest_plugin_libraries(m);
    SearchSpec search;
    if (search_spec(m, plan.out_dir, &search))
      std::printf("search: study '%s' in %s, %d trial(s) of the run(s) below with Optuna's settings (%s)\n",
                  one_line(search.study, 200).c_str(), one_line(search.storage, 4096).c_str(), search.trials,
                  one_line(search.block["parameters"].dump(), 600).c_str());
    if (search.prune_interval > 0)
      std::printf("search: median pruner on the training return every %ld steps (%s)\n",
                  search.prune_interval, one_line(search.block["pruner"].dump(), 300).c_str());
    if (!plan.ledger_dir.empty()) std::printf("ledger: %s\n", one_line(plan.ledger_dir, 4096).c_str());
    // Labels and report names are a manifest's strings: printed on one line each, so that none
    // can move the terminal's cursor or fake a line of this output.
    for (std::size_t r = 0; r < plan.runs.size(); ++r)
      std::printf("  run %zu %s [%s / %s, seed %d] -> %s\n", r,
                  plan.runs[r].label.empty() ? "(no sweep)" : one_line(plan.runs[r].label, 400).c_str(),
                  one_line(plan.runs[r].config.value("method", ""), 200).c_str(),
                  one_line(plan.runs[r].config.value("task", ""), 200).c_str(),
                  plan.runs[r].config.value("seed", 0), one_line(plan.run_dirs[r], 4096).c_str());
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
