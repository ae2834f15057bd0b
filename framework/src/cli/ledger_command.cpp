// priorlab ledger add: compact records of finished runs, for git.
#include <cstdio>
#include <memory>

#include "cli.h"
#include "ledger.h"

namespace priorlab::cli {

void add_ledger_command(CLI::App& app, Host&) {
  auto* cmd = app.add_subcommand("ledger", "The results ledger: compact records of finished runs, kept in git");
  cmd->require_subcommand(1);
  auto* add = cmd->add_subcommand(
      "add", "Record every finished run of an output folder (config, provenance, metrics, updates, eval, best.json; "
             "content hashes of the demonstrations and priors they read) into a ledger folder");
  struct Options {
    std::string out, ledger;
    bool policy = false;
  };
  auto o = std::make_shared<Options>();
  add->add_option("out", o->out, "Output folder of priorlab run")->required();
  add->add_option("ledger", o->ledger, "Ledger folder, e.g. results/paper")->required();
  add->add_flag("--with-policy", o->policy, "Keep the tested policy's weights too (best/agent, else the final one)");
  add->callback([o] {
    LedgerAddResult r = ledger_add(o->out, o->ledger, o->policy);
    for (const auto& name : r.added) std::printf("recorded %s\n", name.c_str());
    for (const auto& why : r.skipped) std::printf("not recorded %s\n", why.c_str());
    std::printf("%s: %zu run(s) recorded, %zu already there, %zu not finished; %d demos/prior record(s) added\n",
                o->ledger.c_str(), r.added.size(), r.already.size(), r.skipped.size(), r.stages);
  });
}

}  // namespace priorlab::cli
