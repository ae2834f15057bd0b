// priorlab docs manifest|components|readmes: reference documentation generated from the schemas.
#include <iostream>
#include <memory>
#include <vector>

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
  struct Readmes {
    std::vector<std::string> files;
    bool check = false;
  };
  auto o = std::make_shared<Readmes>();
  auto* readmes = docs->add_subcommand(
      "readmes",
      "Regenerate the parameter tables of plugin READMEs (blocks \"<!-- parameters KIND/NAME -->\" ... "
      "\"<!-- /parameters -->\") from the loaded components' schemas");
  readmes->add_option("files", o->files, "README.md files")->required()->check(CLI::ExistingFile);
  readmes->add_flag("--check", o->check, "Change nothing; name each file whose tables are stale and exit 1");
  readmes->callback([&host, o] {
    int stale = 0;
    for (const auto& file : o->files) {
      const std::string text = read_text_file(file);
      const std::string updated = with_parameter_tables(text, host.plugins(), file);
      if (updated == text) continue;
      ++stale;
      if (o->check)
        std::cerr << file << ": its parameter tables are not its components' schemas\n";
      else
        write_text_file(file, updated);
    }
    if (o->check && stale) host.exit_code = 1;
  });
}

}  // namespace priorlab::cli
