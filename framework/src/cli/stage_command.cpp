// priorlab _stage --spec FILE: one stage in this process (hidden; the runner starts these).
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "cli/cli.h"
#include "stages/stage.h"

namespace priorlab::cli {

void add_stage_command(CLI::App& app, Host& host) {
  auto* cmd = app.add_subcommand("_stage", "");
  cmd->group("");  // hidden: the runner's
  auto spec_file = std::make_shared<std::string>();
  cmd->add_option("--spec", *spec_file)->required();
  cmd->callback([spec_file, &host] {
    host.exit_code = run_stage_file(*spec_file);
    // A failed stage has recorded why; the libraries it leaves behind (HDF5 after a write the disk
    // refused) can crash in their exit handlers, which would bury that reason under a signal.
    if (host.exit_code == kStageFailed) {
      std::fflush(nullptr);
      std::_Exit(kStageFailed);
    }
  });
}

}  // namespace priorlab::cli
