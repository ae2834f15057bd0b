#include "stages/episodes.h"

#include <algorithm>
#include <cmath>

namespace priorlab {

void DynamicsRecorder::on_step(const Environment&, const StepView& step) {
  const Dynamics& d = step.result.dynamics;
  if (!d.valid) return;
  series_["speed"].push_back(d.speed);
  series_["accel"].push_back(d.accel);
  series_["jerk"].push_back(d.jerk);
  series_["yaw_rate"].push_back(d.yaw_rate);
  series_["curvature"].push_back(d.curvature);
}

void DemoRecorder::on_step(const Environment& env, const StepView& step) {
  const EnvSpec& spec = env.spec();
  const auto* obs = static_cast<const unsigned char*>(step.obs);
  episode_.obs.insert(episode_.obs.end(), obs, obs + spec.obs_bytes());
  for (int d = 0; d < spec.action_dim; ++d) {
    float a = std::clamp(step.action[d], -1.0f, 1.0f);
    float low = spec.action_low.empty() ? -1.0f : spec.action_low[d];
    float high = spec.action_high.empty() ? 1.0f : spec.action_high[d];
    episode_.actions.push_back(raw_action(a, low, high));
  }
  episode_.rewards.push_back(static_cast<float>(step.result.reward));
  episode_.dones.push_back(step.result.terminated ? 1 : 0);
}

json episode_record(int index, int flow, std::uint64_t seed, const EpisodeEnd& end, const EnvSpec& spec) {
  const double duration =
      spec.step_seconds > 0 ? end.length * spec.step_seconds : static_cast<double>(end.length);
  return {{"index", index},
          {"flow", flow},
          {"seed", seed},
          {"outcome", to_string(end.result.outcome)},
          {"success", end.result.outcome == Outcome::success},
          {"return", end.episode_return},
          {"length", end.length},
          {"duration_s", duration}};
}

json summarise_episodes(const json& episodes) {
  std::map<std::string, int> outcomes;
  std::vector<double> durations, returns;
  int successes = 0;
  for (const auto& e : episodes) {
    outcomes[e["outcome"].get<std::string>()]++;
    returns.push_back(e["return"].get<double>());
    if (e["success"].get<bool>()) {
      ++successes;
      durations.push_back(e["duration_s"].get<double>());
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  // Sample standard deviation (n - 1), as the paper's tables report spread over episodes.
  auto sd = [&](const std::vector<double>& v) {
    if (v.size() < 2) return 0.0;
    double m = mean(v), s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  json agg;
  agg["episodes"] = episodes.size();
  agg["successes"] = successes;
  agg["success_rate"] = episodes.empty() ? 0.0 : static_cast<double>(successes) / episodes.size();
  agg["duration_mean_s"] = durations.empty() ? json(nullptr) : json(mean(durations));
  agg["duration_sd_s"] = durations.empty() ? json(nullptr) : json(sd(durations));
  agg["return_mean"] = mean(returns);
  agg["return_sd"] = sd(returns);
  agg["outcomes"] = outcomes;
  return agg;
}

}  // namespace priorlab
