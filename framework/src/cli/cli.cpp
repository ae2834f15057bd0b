#include "cli/cli.h"

#include "execution/process.h"
#include "experiment/plan.h"

#include <cstdio>
#include <iostream>

namespace priorlab::cli {

PluginRegistry& Host::plugins(bool print_errors) {
  std::vector<std::string> paths = PluginRegistry::default_search_paths();
  paths.insert(paths.end(), plugin_paths.begin(), plugin_paths.end());
  registry.load_directories(paths);
  if (print_errors)
    for (const auto& e : registry.errors()) std::fprintf(stderr, "priorlab: plugin error: %s\n", e.c_str());
  return registry;
}

void add_manifest_options(CLI::App* cmd, ManifestOptions& o, const char* ledger_help) {
  cmd->add_option("manifest", o.manifest, "Manifest file")->required();
  cmd->add_option("--set", o.sets, "Override a dotted path, e.g. --set train.steps=2000 (repeatable)");
  if (!ledger_help) return;
  cmd->add_option("--out", o.out_dir,
                  "Output folder (default: the manifest's out_dir, else runs/<manifest name>)");
  cmd->add_option("--ledger", o.ledger_dir, ledger_help);
}

bool load_checked(const std::string& file, const std::vector<std::string>& sets, PluginRegistry& registry,
                  Manifest* manifest) {
  std::vector<ManifestProblem> problems;
  *manifest = load_manifest(file, sets, registry, &problems);
  for (const auto& p : problems) std::fprintf(stderr, "%s\n", p.line().c_str());
  return problems.empty();
}

bool load_plan(Host& host, const ManifestOptions& o, Manifest* manifest, Plan* plan) {
  if (!load_checked(o.manifest, o.sets, host.plugins(), manifest)) return false;
  *plan = make_plan(*manifest, o.out_dir, o.ledger_dir);
  return true;
}

std::vector<std::string> manifest_plugin_libraries(const Manifest& manifest) {
  std::vector<std::string> files;
  for (const auto& dir : manifest.plugin_paths)
    for (const auto& file : PluginRegistry::libraries_in(dir)) files.push_back(file);
  return files;
}

void print_manifest_plugin_libraries(const Manifest& manifest) {
  // A manifest is data, except for this: its plugin folders' libraries are loaded and run.
  for (const auto& file : manifest_plugin_libraries(manifest))
    std::printf("plugins: loads code from %s (plugin_paths; it runs with your rights)\n",
                one_line(file, 4096).c_str());
}

json parse_json_option(const std::string& text, const std::string& option) {
  if (text.empty()) return json::object();
  try {
    return json::parse(text);
  } catch (const json::parse_error&) {
    throw UserError(option + ": not valid JSON: " + text);
  }
}

json block_from(const std::string& name, const std::string& config_text, const std::string& option) {
  json block = parse_json_option(config_text, option);
  if (!block.is_object()) throw UserError(option + ": expected a JSON object");
  block["name"] = name;
  return block;
}

void print_fields(const json& fields, bool as_json) {
  if (as_json) {
    std::cout << fields.dump() << "\n";
    return;
  }
  for (auto it = fields.begin(); it != fields.end(); ++it)
    std::cout << it.key() << ": " << it.value().dump() << "\n";
}

}  // namespace priorlab::cli
