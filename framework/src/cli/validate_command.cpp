// priorlab validate: a manifest checked against the schemas and the loaded plugins.
#include <cstdio>
#include <memory>

#include "cli/cli.h"

namespace priorlab::cli {

void add_validate_command(CLI::App& app, Host& host) {
  auto* cmd = app.add_subcommand(
      "validate", "Check a manifest: exit 0 when valid, 2 with FILE:/pointer: reason lines when not");
  auto o = std::make_shared<ManifestOptions>();
  add_manifest_options(cmd, *o);
  cmd->callback([o, &host] {
    Manifest m;
    if (!load_checked(o->manifest, o->sets, host.plugins(), &m)) {
      host.exit_code = 2;
      return;
    }
    std::printf("%s: valid (%zu run%s)\n", o->manifest.c_str(), m.runs.size(), m.runs.size() == 1 ? "" : "s");
    print_manifest_plugin_libraries(m);
  });
}

}  // namespace priorlab::cli
