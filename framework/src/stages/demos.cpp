#include "stages/demos.h"

#include <optional>

#include "priorlab/demo_file.h"
#include "stages/episodes.h"
#include "stages/scene_trace.h"
#include "stages/stage.h"

namespace priorlab {

namespace {
// One demonstrator episode; `record` (when given) keeps its frames and raw actions. Stops at
// once (the episode unfinished) on a hard stop request.
EpisodeEnd drive(EpisodeDriver& driver, Demonstrator& demonstrator, const ResetOptions& reset,
                 DemoEpisode* record, EpisodeObserver* also = nullptr) {
  DemonstratorPolicy policy(demonstrator);
  EpisodeLimits limits;
  limits.stop = [] { return stop_level() >= 2; };
  std::vector<EpisodeObserver*> observers;
  std::optional<DemoRecorder> recorder;
  if (record) observers.push_back(&recorder.emplace(*record));
  if (also) observers.push_back(also);
  return driver.run(policy, reset, observers, limits);
}
}  // namespace

json collect_demonstrations(Environment& env, Demonstrator& demonstrator, const std::string& name,
                            const std::string& file, const CollectOptions& o, Log* log,
                            ProgressFile* progress, SceneTrace* trace) {
  const EnvSpec& spec = env.spec();
  DemoWriter writer(file, spec, name, demonstrator.style());
  const int flows = o.split == Split::test ? spec.test_flows : spec.train_flows;
  long attempt = writer.attempts();
  EpisodeDriver driver(env);
  while (writer.episodes() < o.count && attempt < o.max_attempts && stop_level() == 0) {
    int flow = flows > 0 ? static_cast<int>(attempt % flows) : -1;
    std::uint64_t episode_seed = seeds::demo_episode(o.seed, attempt);
    DemoEpisode e;
    e.scenario = spec.name;
    e.style = demonstrator.style();
    e.flow = flow;
    e.seed = episode_seed;
    if (trace) trace->episode(writer.episodes(), flow);  // the index the file gives it if kept
    EpisodeEnd end = drive(driver, demonstrator, {episode_seed, o.split, flow}, &e, trace);
    const StepResult& r = end.result;
    const bool gave_up = end.gave_up;
    if (!r.done() && !gave_up) break;  // stopped at once: the episode is not finished
    ++attempt;
    e.success = !gave_up && r.outcome == Outcome::success;
    const bool kept = e.success || (o.keep_all && !gave_up);
    if (kept) writer.add(e);
    if (trace) trace->finish(kept);
    writer.set_attempts(attempt);
    if (log)
      log->write(LogLevel::info, "demos",
                 "attempt " + std::to_string(attempt) + " flow " + std::to_string(flow) + ": " +
                     (gave_up ? "given up" : to_string(r.outcome)) + ", " + std::to_string(e.length) +
                     " steps; kept " + std::to_string(writer.episodes()) + "/" + std::to_string(o.count));
    if (progress) progress->update(writer.episodes(), {{"attempts", attempt}});
  }
  writer.close();
  return {{"episodes", writer.episodes()},
          {"attempts", attempt},
          {"success_rate", attempt ? static_cast<double>(writer.episodes()) / attempt : 0.0}};
}

json evaluate_demonstrator(Environment& env, Demonstrator& demonstrator, Split split, int episodes,
                           std::uint64_t seed, SceneTrace* trace) {
  const EnvSpec& spec = env.spec();
  const int flows = split == Split::test ? spec.test_flows : spec.train_flows;
  if (episodes <= 0) episodes = flows > 0 ? flows : 20;
  json results = json::array();
  EpisodeDriver driver(env);
  for (int i = 0; i < episodes && stop_level() == 0; ++i) {
    int flow = flows > 0 ? i % flows : -1;
    std::uint64_t episode_seed = seeds::demo_evaluation_episode(seed, i);
    if (trace) trace->episode(i, flow);
    EpisodeEnd end = drive(driver, demonstrator, {episode_seed, split, flow}, nullptr, trace);
    if (trace) trace->finish(true);
    const StepResult& r = end.result;
    const bool gave_up = end.gave_up;
    double duration = env.scene().time;
    results.push_back({{"index", i},
                       {"flow", flow},
                       {"seed", episode_seed},
                       {"outcome", gave_up ? "given_up" : to_string(r.outcome)},
                       {"success", !gave_up && r.outcome == Outcome::success},
                       {"duration_s", duration},
                       {"return", end.episode_return}});
  }
  return {{"split", to_string(split)}, {"episodes", results}, {"aggregate", summarise_episodes(results)}};
}

}  // namespace priorlab
