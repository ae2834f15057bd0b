// priorlab docs manifest|components: reference documentation generated from the schemas.
#include <iostream>

#include "cli/cli.h"
#include "core/docs.h"

namespace priorlab::cli {

void add_docs_command(CLI::App& app, Host& host) {
  auto* docs = app.add_subcommand("docs", "Print reference documentation generated from the schemas");
  docs->require_subcommand(1);
  docs->add_subcommand("manifest", "The manifest reference (markdown)")->callback([] {
    std::cout << manifest_reference();
  });
  docs->add_subcommand("components", "Every loaded component's parameters (markdown)")->callback([&host] {
    std::cout << components_reference(host.plugins());
  });
}

}  // namespace priorlab::cli
