// priorlab: the host program. Subcommands follow docs/architecture.md's command-line contract;
// each lives in cli/<name>_command.cpp.
#include <cstdio>
#include <filesystem>

#include <malloc.h>

#include "cli/cli.h"
#include "core/kernels.h"
#include "execution/process.h"
#include "priorlab/files.h"

namespace fs = std::filesystem;
using namespace priorlab;

int main(int argc, char** argv) {
  // Keep large blocks (a batch of 32 bird's-eye stacks is 7 MB of floats) on the heap instead of
  // mmap/munmap per allocation: glibc's default returns them to the kernel after each update and
  // pays page faults on the next, which doubled the update time (docs/agents.md).
  ::mallopt(M_MMAP_THRESHOLD, 256 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  set_program_arguments(argc, argv);  // a stage in portable mode may execute itself again
  CLI::App app{
      "priorlab: deep RL with imitative expert priors for autonomous driving.\n"
      "Runs JSON experiment manifests through plugins (environments, demonstrators, priors,\n"
      "regularisers, agents). See docs/ for the manifest reference and run-folder format."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("priorlab ") + PRIORLAB_VERSION);
  cli::Host host;
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  host.executable = ec ? fs::absolute(argv[0]).string() : self.string();
  app.add_option("--plugin-path", host.plugin_paths,
                 "Extra plugin folder (repeatable); PRIORLAB_PLUGIN_PATH too");
  cli::add_plugins_command(app, host);
  cli::add_validate_command(app, host);
  cli::add_plan_command(app, host);
  cli::add_run_command(app, host);
  cli::add_status_command(app, host);
  cli::add_ledger_command(app, host);
  cli::add_report_command(app, host);
  cli::add_bench_command(app, host);
  cli::add_env_command(app, host);
  cli::add_demos_command(app, host);
  cli::add_docs_command(app, host);
  cli::add_stage_command(app, host);
  // The subcommand runs in its callback, inside parse(): its own errors come out of it too.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const files::IoError& e) {
    // The system refused a write: not the user's mistake.
    std::fprintf(stderr, "priorlab: %s\n", one_line(e.what(), 100000).c_str());
    return 1;
  } catch (const UserError& e) {
    // One line, whatever a manifest's or ledger's strings quoted in the message hold.
    std::fprintf(stderr, "priorlab: %s\n", one_line(e.what(), 100000).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "priorlab: %s\n", one_line(error_text(e), 100000).c_str());
    return 1;
  }
  return host.exit_code;
}
