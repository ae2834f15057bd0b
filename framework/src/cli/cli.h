// The priorlab command line: one file per subcommand (plugins, validate, plan, run, ledger,
// report, bench, env, demos, docs, and the runner's hidden _stage). Each add_*_command declares
// its subcommand's options on the app and a callback that runs it; main.cpp only wires them.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/json_util.h"
#include "core/plugin_registry.h"
#include "experiment/manifest.h"
#include "experiment/plan.h"

namespace priorlab::cli {

// What every subcommand shares: the global options and the plugins, loaded on demand.
struct Host {
  std::string executable;                 // this program, for the runner's stage processes
  std::vector<std::string> plugin_paths;  // --plugin-path
  PluginRegistry registry;
  int exit_code = 0;  // set by the subcommand that ran

  // Loads the default plugin folders and --plugin-path ones; prints load errors when asked.
  PluginRegistry& plugins(bool print_errors = true);
};

// The options of the subcommands that read a manifest: the file and --set; with the output
// folders, --out and --ledger (`ledger_help` says what the ledger does for the subcommand).
struct ManifestOptions {
  std::string manifest, out_dir, ledger_dir;
  std::vector<std::string> sets;
};
void add_manifest_options(CLI::App* cmd, ManifestOptions& options, const char* ledger_help = nullptr);

// The manifest of `options` loaded, checked and planned; false (its problems printed) when it is
// not valid.
bool load_plan(Host& host, const ManifestOptions& options, Manifest* manifest, Plan* plan);

// Loads and checks a manifest; prints each problem as FILE:/pointer: reason.
bool load_checked(const std::string& file, const std::vector<std::string>& sets, PluginRegistry& registry,
                  Manifest* manifest);
// The plugin libraries a manifest's plugin_paths load: code that runs with the user's rights, so
// validate and plan name each one ("plugins: loads code from FILE (plugin_paths)").
std::vector<std::string> manifest_plugin_libraries(const Manifest& manifest);
void print_manifest_plugin_libraries(const Manifest& manifest);
// A JSON option's value ({} when empty), or a UserError naming the option.
json parse_json_option(const std::string& text, const std::string& option);
// A component block {"name": name, ...config}.
json block_from(const std::string& name, const std::string& config_text, const std::string& option);
// A flat JSON object as "key: value" lines, or one JSON line.
void print_fields(const json& fields, bool as_json);

void add_plugins_command(CLI::App& app, Host& host);
void add_validate_command(CLI::App& app, Host& host);
void add_plan_command(CLI::App& app, Host& host);
void add_run_command(CLI::App& app, Host& host);
void add_status_command(CLI::App& app, Host& host);
void add_ledger_command(CLI::App& app, Host& host);
void add_report_command(CLI::App& app, Host& host);
void add_bench_command(CLI::App& app, Host& host);
void add_env_command(CLI::App& app, Host& host);
void add_demos_command(CLI::App& app, Host& host);
void add_docs_command(CLI::App& app, Host& host);
void add_stage_command(CLI::App& app, Host& host);

}  // namespace priorlab::cli
