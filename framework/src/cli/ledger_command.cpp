// priorlab ledger add: compact records of finished runs, for git.
#include <cstdio>
#include <memory>

#include "cli/cli.h"
#include "core/plugin_registry.h"
#include "records/ledger.h"

namespace priorlab::cli {

void add_ledger_command(CLI::App& app, Host& host) {
  auto* cmd =
      app.add_subcommand("ledger", "The results ledger: compact records of finished runs, kept in git");
  cmd->require_subcommand(1);
  auto* add = cmd->add_subcommand(
      "add",
      "Record every finished run of an output folder (config, provenance, metrics, updates, eval, best.json; "
      "content hashes of the demonstrations and priors they read) into a ledger folder");
  struct Options {
    std::string out, ledger;
    bool policy = false;
  };
  auto o = std::make_shared<Options>();
  add->add_option("out", o->out, "Output folder of priorlab run")->required();
  add->add_option("ledger", o->ledger, "Ledger folder, e.g. results/paper")->required();
  add->add_flag("--with-policy", o->policy,
                "Keep the tested policy's weights too (best/agent, else the final one)");
  add->callback([o] {
    LedgerAddResult r = ledger_add(o->out, o->ledger, o->policy);
    for (const auto& name : r.added) std::printf("recorded %s\n", name.c_str());
    for (const auto& why : r.skipped) std::printf("not recorded %s\n", why.c_str());
    std::printf(
        "%s: %zu run(s) recorded, %zu already there, %zu not finished; %d demos/prior record(s) added\n",
        o->ledger.c_str(), r.added.size(), r.already.size(), r.skipped.size(), r.stages);
  });

  auto* migrate = cmd->add_subcommand(
      "migrate",
      "Bring a ledger of an older format to this priorlab's: recorded keys recomputed where a key's "
      "definition changed (format 2: the eval keys of unseeded runs hold the run seed)");
  auto dir = std::make_shared<std::string>();
  migrate->add_option("ledger", *dir, "Ledger folder, e.g. results/paper")->required();
  migrate->callback([dir, &host] {
    PluginRegistry& registry = host.plugins();
    LedgerMigration m = ledger_migrate(*dir, [&](const json& config) {
      const json agent = config.value("train", json::object()).value("agent", json());
      if (agent.is_null()) throw UserError(*dir + ": a recorded config.json has no train.agent");
      return registry.needs(ComponentKind::agent, agent).seeded;
    });
    for (const auto& c : m.changed) std::printf("migrated %s\n", c.c_str());
    std::printf("%s: ledger format %d -> %d, %zu record(s) changed\n", dir->c_str(), m.from, m.to,
                m.changed.size());
  });
}

}  // namespace priorlab::cli
