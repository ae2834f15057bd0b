// The demos stage: a demonstrator drives the environment; successful episodes are written to
// demos.h5 as they finish (flushed), so an interrupted collection keeps them and resumes.
#include <filesystem>

#include "priorlab/demo_file.h"
#include "priorlab/demonstrator.h"
#include "records/checksums.h"
#include "stages/demos.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

int run_demos_stage(StageRun& stage) {
  const json& demos = stage.run["demos"];
  if (demos.contains("file")) {
    // An existing file: check it and link it in place of a collection.
    std::string file = demos["file"].get<std::string>();
    DemoReader reader(file);
    fs::path target = fs::path(stage.dir) / "demos.h5";
    fs::remove(target);
    fs::create_symlink(fs::absolute(file), target);
    write_checksums(stage.dir, {"demos.h5"});  // a later change of the linked file is refused
    stage.status({{"result", {{"episodes", reader.info().episodes}, {"source", file}}}});
    return kStageOk;
  }
  Context ctx = stage.context(seeds::demos);
  ctx.seed =
      mix_seed(demos["seed"].get<std::uint64_t>(), seeds::demos);  // the demos' own seed, not the run's
  auto env = stage.registry.create_as<Environment>(ComponentKind::environment, stage.run["env"], ctx);
  ctx.env_spec = &env->spec();  // the demonstrator drives this environment (its step length)
  auto demonstrator =
      stage.registry.create_as<Demonstrator>(ComponentKind::demonstrator, demos["demonstrator"], ctx);
  CollectOptions options;
  options.count = demos["count"].get<int>();
  options.max_attempts = demos["max_attempts"].get<long>();
  options.seed = demos["seed"].get<std::uint64_t>();
  options.split = demos.at("split").get<std::string>() == "test" ? Split::test : Split::train;
  options.keep_all = demos.at("keep").get<std::string>() == "all";
  ProgressFile progress(stage.dir, "demos", options.count);
  json result =
      collect_demonstrations(*env, *demonstrator, demos["demonstrator"].value("name", std::string()),
                             (fs::path(stage.dir) / "demos.h5").string(), options, &stage.log, &progress);
  stage.status({{"result", result}});
  env->close();
  if (stop_level() > 0) return kStageInterrupted;
  if (result["episodes"].get<int>() < options.count)
    throw UserError("only " + result["episodes"].dump() + " of " + std::to_string(options.count) +
                    " demonstrations kept in " + result["attempts"].dump() +
                    " attempts (raise demos.max_attempts)");
  write_checksums(stage.dir, {"demos.h5"});
  return kStageOk;
}

}  // namespace priorlab
