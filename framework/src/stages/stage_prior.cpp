// The prior stage: fits pi_E on the demonstrations (paper Sec. III-B, III-C) and saves it.
#include <cmath>
#include <filesystem>

#include "priorlab/episode.h"

#include "priorlab/prior.h"
#include "records/checksums.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

int run_prior_stage(StageRun& stage) {
  std::string demos = stage.demonstrations_file();
  if (demos.empty()) throw UserError("the prior stage has no demonstrations as input");
  Context ctx = stage.context(seeds::prior);
  ctx.seed = prior_fit_seed(stage.run.at("prior"));  // shared across run seeds
  auto env = stage.registry.create_as<Environment>(ComponentKind::environment, stage.run["env"], ctx);
  ctx.env_spec = &env->spec();
  auto prior =
      stage.registry.create_as<Prior>(ComponentKind::prior, prior_plugin_block(stage.run.at("prior")), ctx);
  PriorFitReport report = prior->fit(demos, stage.dir);
  // A fit that diverged is not saved: nothing downstream may read a prior of NaN weights.
  for (const auto& [name, value] : report.final)
    if (!std::isfinite(value))
      throw NonFiniteError("prior fit: " + name + " = " + non_finite_name(value) +
                           "; the prior was not saved");
  fs::path out = fs::path(stage.dir) / "prior";
  fs::create_directories(out);
  prior->save(out.string());
  write_checksums(stage.dir, {"prior"});
  stage.status({{"result", report.final}, {"metrics_csv", report.metrics_csv}});
  return kStageOk;
}

}  // namespace priorlab
