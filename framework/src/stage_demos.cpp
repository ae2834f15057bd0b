// The demos stage: a demonstrator drives the environment; successful episodes are written to
// demos.h5 as they finish (flushed), so an interrupted collection keeps them and resumes.
#include <filesystem>

#include "demo_file.h"
#include "priorlab/demonstrator.h"
#include "stage.h"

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
    stage.status({{"result", {{"episodes", reader.info().episodes}, {"source", file}}}});
    return kStageOk;
  }
  const int count = demos["count"].get<int>();
  const long max_attempts = demos["max_attempts"].get<long>();
  const std::uint64_t seed = demos["seed"].get<std::uint64_t>();
  const Split split = demos.value("split", "train") == "test" ? Split::test : Split::train;

  Context ctx = stage.context(21);
  ctx.seed = mix_seed(seed, 21);  // the demos' own seed, not the run's
  auto env = stage.registry.create_as<Environment>(ComponentKind::environment, stage.run["env"], ctx);
  auto demonstrator = stage.registry.create_as<Demonstrator>(ComponentKind::demonstrator,
                                                             demos["demonstrator"], ctx);
  const EnvSpec& spec = env->spec();
  std::string name = demos["demonstrator"].value("name", std::string());
  DemoWriter writer((fs::path(stage.dir) / "demos.h5").string(), spec, name, demonstrator->style());
  const int flows = split == Split::test ? spec.test_flows : spec.train_flows;
  ProgressFile progress(stage.dir, "demos", count);

  std::vector<unsigned char> obs(spec.obs_bytes());
  std::vector<float> action(spec.action_dim);
  long attempt = writer.attempts();
  long successes = writer.episodes();
  while (writer.episodes() < count && attempt < max_attempts) {
    if (stop_level() >= 1) return kStageInterrupted;
    int flow = flows > 0 ? static_cast<int>(attempt % flows) : -1;
    std::uint64_t episode_seed = mix_seed(seed, 3000000 + attempt);
    env->reset({episode_seed, split, flow}, obs.data());
    demonstrator->begin_episode(env->scene());
    DemoEpisode e;
    e.scenario = spec.name;
    e.style = demonstrator->style();
    e.flow = flow;
    e.seed = episode_seed;
    StepResult r;
    bool gave_up = false;
    do {
      if (!demonstrator->act(obs.data(), env->scene(), action.data())) {
        gave_up = true;
        break;
      }
      e.obs.insert(e.obs.end(), obs.begin(), obs.end());
      for (int d = 0; d < spec.action_dim; ++d) {
        float a = std::max(-1.0f, std::min(1.0f, action[d]));
        float low = spec.action_low.empty() ? -1.0f : spec.action_low[d];
        float high = spec.action_high.empty() ? 1.0f : spec.action_high[d];
        e.actions.push_back(raw_action(a, low, high));
      }
      r = env->step(action.data(), obs.data());
      ++e.length;
    } while (!r.done() && stop_level() < 2);
    ++attempt;
    e.success = !gave_up && r.outcome == Outcome::success;
    if (e.success) {
      writer.add(e);
      ++successes;
    }
    writer.set_attempts(attempt);
    stage.log.info("demos", "attempt " + std::to_string(attempt) + " flow " + std::to_string(flow) +
                                ": " + (gave_up ? "given up" : to_string(r.outcome)) + ", " +
                                std::to_string(e.length) + " steps; kept " +
                                std::to_string(writer.episodes()) + "/" + std::to_string(count));
    progress.update(writer.episodes(), {{"attempts", attempt}});
  }
  stage.status({{"result", {{"episodes", writer.episodes()}, {"attempts", attempt},
                            {"success_rate", attempt ? static_cast<double>(successes) / attempt : 0.0}}}});
  if (writer.episodes() < count)
    throw UserError("only " + std::to_string(writer.episodes()) + " of " + std::to_string(count) +
                    " demonstrations succeeded in " + std::to_string(max_attempts) +
                    " attempts (raise demos.max_attempts)");
  env->close();
  return kStageOk;
}

}  // namespace priorlab
