// priorlab plugins: every loaded component.
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/cli.h"

namespace priorlab::cli {

void add_plugins_command(CLI::App& app, Host& host) {
  auto* cmd = app.add_subcommand("plugins", "List every loaded component: kind, name, library, version");
  struct Options {
    bool json = false, schemas = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_flag("--json", o->json, "JSON output (with each component's config schema)");
  cmd->add_flag("--schemas", o->schemas, "Print each component's config schema");
  cmd->callback([o, &host] {
    PluginRegistry& registry = host.plugins(!o->json);
    if (o->json) {
      json out = {{"components", json::array()}, {"errors", registry.errors()}, {"abi_version", kAbiVersion}};
      for (const auto* c : registry.components())
        out["components"].push_back({{"kind", to_string(c->kind)},
                                     {"name", c->name},
                                     {"library", c->library},
                                     {"version", c->library_version},
                                     {"file", c->file},
                                     {"description", c->description},
                                     {"config_schema", c->schema.document()}});
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::printf("%-13s %-20s %-16s %-8s %s\n", "KIND", "NAME", "LIBRARY", "VERSION", "DESCRIPTION");
    for (const auto* c : registry.components()) {
      std::printf("%-13s %-20s %-16s %-8s %s\n", to_string(c->kind), c->name.c_str(), c->library.c_str(),
                  c->library_version.c_str(), c->description.c_str());
      if (o->schemas) std::printf("%s\n", c->schema.document().dump(2).c_str());
    }
  });
}

}  // namespace priorlab::cli
