#include "demos.h"

#include <algorithm>

#include "priorlab/demo_file.h"
#include "stage.h"

namespace priorlab {

namespace {
// One demonstrator episode; `record` keeps its frames and raw actions.
StepResult drive(Environment& env, Demonstrator& demonstrator, const ResetOptions& reset,
                 DemoEpisode* record, bool* gave_up) {
  const EnvSpec& spec = env.spec();
  std::vector<unsigned char> obs(spec.obs_bytes());
  std::vector<float> action(spec.action_dim);
  env.reset(reset, obs.data());
  demonstrator.begin_episode(env.scene());
  StepResult r;
  *gave_up = false;
  long length = 0;
  do {
    if (!demonstrator.act(obs.data(), env.scene(), action.data())) {
      *gave_up = true;
      break;
    }
    if (record) {
      record->obs.insert(record->obs.end(), obs.begin(), obs.end());
      for (int d = 0; d < spec.action_dim; ++d) {
        float a = std::clamp(action[d], -1.0f, 1.0f);
        float low = spec.action_low.empty() ? -1.0f : spec.action_low[d];
        float high = spec.action_high.empty() ? 1.0f : spec.action_high[d];
        record->actions.push_back(raw_action(a, low, high));
      }
    }
    r = env.step(action.data(), obs.data());
    ++length;
  } while (!r.done() && stop_level() < 2);
  if (record) record->length = length;
  return r;
}
}  // namespace

json collect_demonstrations(Environment& env, Demonstrator& demonstrator, const std::string& name,
                            const std::string& file, const CollectOptions& o, Log* log,
                            ProgressFile* progress) {
  const EnvSpec& spec = env.spec();
  DemoWriter writer(file, spec, name, demonstrator.style());
  const int flows = o.split == Split::test ? spec.test_flows : spec.train_flows;
  long attempt = writer.attempts();
  while (writer.episodes() < o.count && attempt < o.max_attempts && stop_level() == 0) {
    int flow = flows > 0 ? static_cast<int>(attempt % flows) : -1;
    std::uint64_t episode_seed = mix_seed(o.seed, 3000000 + attempt);
    DemoEpisode e;
    e.scenario = spec.name;
    e.style = demonstrator.style();
    e.flow = flow;
    e.seed = episode_seed;
    bool gave_up = false;
    StepResult r = drive(env, demonstrator, {episode_seed, o.split, flow}, &e, &gave_up);
    if (!r.done() && !gave_up) break;  // stopped at once: the episode is not finished
    ++attempt;
    e.success = !gave_up && r.outcome == Outcome::success;
    if (e.success || (o.keep_all && !gave_up)) writer.add(e);
    writer.set_attempts(attempt);
    if (log)
      log->write(LogLevel::info, "demos",
                 "attempt " + std::to_string(attempt) + " flow " + std::to_string(flow) + ": " +
                     (gave_up ? "given up" : to_string(r.outcome)) + ", " + std::to_string(e.length) +
                     " steps; kept " + std::to_string(writer.episodes()) + "/" + std::to_string(o.count));
    if (progress) progress->update(writer.episodes(), {{"attempts", attempt}});
  }
  return {{"episodes", writer.episodes()}, {"attempts", attempt},
          {"success_rate", attempt ? static_cast<double>(writer.episodes()) / attempt : 0.0}};
}

json evaluate_demonstrator(Environment& env, Demonstrator& demonstrator, Split split, int episodes,
                           std::uint64_t seed) {
  const EnvSpec& spec = env.spec();
  const int flows = split == Split::test ? spec.test_flows : spec.train_flows;
  if (episodes <= 0) episodes = flows > 0 ? flows : 20;
  json results = json::array();
  for (int i = 0; i < episodes && stop_level() == 0; ++i) {
    int flow = flows > 0 ? i % flows : -1;
    std::uint64_t episode_seed = mix_seed(seed, 4000000 + i);
    DemoEpisode e;
    bool gave_up = false;
    StepResult r = drive(env, demonstrator, {episode_seed, split, flow}, nullptr, &gave_up);
    double duration = env.scene().time;
    results.push_back({{"index", i}, {"flow", flow}, {"seed", episode_seed},
                       {"outcome", gave_up ? "given_up" : to_string(r.outcome)},
                       {"success", !gave_up && r.outcome == Outcome::success},
                       {"duration_s", duration}, {"return", 0.0}});
  }
  return {{"split", to_string(split)}, {"episodes", results}, {"aggregate", summarise_episodes(results)}};
}

}  // namespace priorlab
